"""The ``pyskin`` command line: ``info``, ``pose``, ``render``, ``bake``, ``batch`` and ``convert``.

The only module that knows argparse and tqdm: the commands parse their arguments here and call
the library (pyskin.model, pyskin.render, pyskin.bake, pyskin.video; only pyskin.video writes
images, importing Pillow and imageio-ffmpeg when it does).
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import math
import os
import sys
import traceback
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import data
from ._checks import GLTF_SUFFIXES, METHODS
from .bake import bake
from .clip import Clip
from .clip_file import load_clip
from .distortion import distortion
from .gltf import save_gltf
from .gltf.container import read_document
from .model import Model, load_model, save_obj
from .render import distortion_colors, method_difference_colors, render, weight_colors
from .video import export_video, require, video_format

__all__ = ["main", "build_parser", "model_help", "parse_rotation", "parse_size", "apply_rotations",
           "weight_report", "find_clip", "is_animation"]


def model_help() -> str:
    """The help text of a MODEL argument: what names a model, with the bundled names."""
    return (f"a .gltf/.glb file, a model stem or any of its .skel/.obj/.attach files, or a bundled model "
            f"({', '.join(data.names())})")


def parse_rotation(text: str) -> Tuple[int, float, float, float]:
    """Parse ``J=rx,ry,rz`` (degrees) into (joint, rx, ry, rz) with the angles in radians."""
    joint, sep, angles = text.partition("=")
    parts = angles.split(",")
    try:
        if not sep or len(parts) != 3:
            raise ValueError
        j = int(joint)
        rx, ry, rz = (math.radians(float(a)) for a in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected J=rx,ry,rz in degrees (e.g. 3=0,0,45), got {text!r}") from None
    if not all(math.isfinite(a) for a in (rx, ry, rz)):
        raise argparse.ArgumentTypeError(f"angles must be finite, got {text!r}")
    return j, rx, ry, rz


def parse_size(text: str, smallest: Tuple[int, int] = (1, 1), example: str = "800x600") -> Tuple[int, int]:
    """Parse a command-line size ``WxH``; argparse.ArgumentTypeError unless both are in
    smallest..16384."""
    w, sep, h = text.lower().partition("x")
    try:
        if not sep:
            raise ValueError
        size = int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH such as {example}, got {text!r}") from None
    if not (smallest[0] <= size[0] <= 16384 and smallest[1] <= size[1] <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must be at least {smallest[0]}x{smallest[1]} "
                                         f"and at most 16384, got {text!r}")
    return size


def apply_rotations(model: Model, rotations: Sequence[Tuple[int, float, float, float]]) -> None:
    """Set each (joint, rx, ry, rz) on the model; IndexError names a bad joint."""
    for j, rx, ry, rz in rotations:
        model.set_rotation(j, rx, ry, rz)


def weight_report(model: Model) -> List[str]:
    """Lines describing the model's weights: renormalised rows, influences, joints without
    weight."""
    if model.num_vertices == 0:
        return ["no mesh: a skeleton only (render draws its bones)"]
    offsets, joints, _ = model.weights_sparse()
    counts = np.diff(offsets.astype(np.int64))
    used = np.zeros(model.num_joints, bool)
    used[model.columns[joints]] = True  # weights index columns, each of one joint
    unused = [j for j in range(model.num_joints) if not used[j]]
    return [
        f"rows renormalised: {model.rows_renormalised} of {model.num_vertices} "
        f"(largest |sum - 1| before: {model.max_row_error:.3g})",
        f"influences per vertex: max {int(counts.max())}, mean {counts.mean():.2f}",
        "joints without weight: " + (", ".join(map(str, unused)) if unused else "none"),
    ]


def _load(args: argparse.Namespace) -> Model:
    """The MODEL argument, with --skin for glTF files."""
    skin = getattr(args, "skin", None)
    if Path(args.model).suffix in GLTF_SUFFIXES:
        return load_model(args.model, skin=skin)
    if skin is not None:
        raise ValueError(f"--skin applies to .gltf/.glb files only, not {args.model}")
    return load_model(args.model)


def find_clip(model: Model, name: Optional[str], clip_file: Optional[str] = None) -> Clip:
    """The clip in ``clip_file`` (pose JSON, joints matched by name), else the model's clip
    ``name`` (the first clip when None); ValueError names the clips there are."""
    if clip_file is not None:
        if name is not None:
            raise ValueError("give --clip NAME or --clip-file FILE, not both")
        return load_clip(clip_file, model)
    if not model.clips:
        raise ValueError(f"{model.name} has no clips (give one with --clip-file FILE, a pose JSON clip)")
    names = [c.name for c in model.clips]
    if name is None:
        return model.clips[0]
    if name in names:
        return model.clips[names.index(name)]
    raise ValueError(f"{model.name} has no clip named {name!r} (clips: {', '.join(map(repr, names))})")


def apply_clip(model: Model, name: Optional[str], time: Optional[float], clip_file: Optional[str] = None) -> None:
    """Pose the model by its clip ``name`` (the first clip when None), or the clip in
    ``clip_file``, at ``time`` seconds (the clip's start when None); nothing without any."""
    if name is None and time is None and clip_file is None:
        return
    clip = find_clip(model, name, clip_file)
    t = clip.start if time is None else time
    model.set_local_transforms(clip.sample(t))
    if clip.num_morph_targets and clip.num_morph_targets == model.num_morph_targets:
        model.set_morph_weights(clip.sample_morph_weights(t))


def is_animation(output: str) -> bool:
    """True for outputs that hold a clip's frames: .mp4, .gif, or a PNG sequence (``%04d``)."""
    return Path(output).suffix.lower() in (".mp4", ".gif") or "%" in Path(output).name


def _info(args: argparse.Namespace) -> int:
    model = _load(args)
    lo, hi = model.bounds()
    source = next(iter(model.paths.values()), None)
    print(f"model: {model.name}" + (f" ({source})" if source is not None else ""))
    if "gltf" in model.paths:
        skins = read_document(Path(model.paths["gltf"])).json.get("skins", [])
        skin = getattr(args, "skin", None)
        print(f"skins: {len(skins)} (" + ("the whole default scene" if skin is None else f"showing skins[{skin}]")
              + ")")
    roots = [j for j, p in enumerate(model.parents) if p < 0]
    print(f"joints: {model.num_joints} ({len(roots)} root{'s' if len(roots) != 1 else ''}), "
          f"vertices: {model.num_vertices}, triangles: {model.num_faces}")
    print(f"bounds: min {np.array2string(lo, precision=4)} max {np.array2string(hi, precision=4)}")
    for line in weight_report(model):
        print(line)
    if getattr(args, "weights", False) and model.num_vertices:
        from .weights import report  # the histogram and what only the root moves
        r = report(model)
        total = model.num_vertices
        print("influences per vertex, histogram: " + ", ".join(
            f"{k}: {n} ({n / total:.1%})" for k, n in sorted(r.influences.items())))
        print(f"vertices only the root moves (no bone reaches them): {r.unreached}")
    for clip in model.clips:
        frames = f", {1 / clip.frame_time:.4g} fps (frame time {clip.frame_time:g} s)" if clip.frame_time else ""
        print(f"clip: {clip.name!r} from {clip.start:g} s to {clip.end:g} s, {len(clip.keys)} keys{frames}")
    for k, part in enumerate(model.parts or []):
        how = (f"skins[{part.skin}]" if part.skin is not None or part.node is None
               else f"follows joint {part.node} ({model.joint_names[part.node]!r})")
        print(f"part {k}: {part.name!r}, {how}, vertices {part.vertices[0]}..{part.vertices[1]}, "
              f"faces {part.faces[0]}..{part.faces[1]}"
              + (f", material {part.material}" if part.material is not None else ""))
    weights = model.morph_weights
    for k, name in enumerate(model.morph_names):
        print(f"morph target {k}: {name!r}, default weight {float(weights[k]):g}")
    for note in model.notes:
        print(f"skipped: {note}")
    return 0


def _pose(args: argparse.Namespace) -> int:
    model = _load(args)
    apply_clip(model, args.clip, args.time, args.clip_file)
    apply_rotations(model, args.rot)
    save_obj(args.output, model.skin(args.method), model.faces)
    print(f"wrote {args.output} ({model.num_vertices} vertices, {model.num_faces} triangles, {args.method})")
    return 0


def _compare(args: argparse.Namespace) -> int:
    """pyskin compare MODEL --rot ...: both methods' distortion (pyskin.distortion) in the pose."""
    model = _load(args)
    apply_clip(model, args.clip, args.time, args.clip_file)
    apply_rotations(model, args.rot)
    lbs, dqs = model.skin("lbs"), model.skin("dqs")
    gap = np.linalg.norm(lbs.astype(np.float64) - dqs, axis=1) / max(float(model.extent()), 1e-12)
    print(f"{model.name}: {model.num_vertices} vertices; change against a rigid motion of the bind mesh, "
          f"per vertex over its one-ring (docs/conventions.md)")
    print(f"{'':6} {'measure':8} {'mean |change|':>14} {'worst':>9}")
    for method, verts in (("lbs", lbs), ("dqs", dqs)):
        for measure, (mean, worst) in distortion(model, verts).summary().items():
            print(f"{method:6} {measure:8} {mean:>13.2%} {worst:>+9.1%}")
    print(f"LBS vs DQS: vertices apart by {gap.mean():.3%} of the size on average, {gap.max():.2%} at most")
    return 0


def _size(args: argparse.Namespace, default: Tuple[int, int]) -> Tuple[int, int]:
    w, h = args.size if args.size is not None else default
    for value, what in ((args.width, "--width"), (args.height, "--height")):
        if value is not None and not 1 <= value <= 16384:
            raise ValueError(f"{what} must be in 1..16384, got {value}")
    return (args.width or w), (args.height or h)


def _render(args: argparse.Namespace) -> int:
    if is_animation(args.output):
        return _render_clip(args)
    try:
        from PIL import Image
    except ImportError:
        raise OSError("pyskin render needs Pillow to write PNG files (pip install pillow)") from None
    model = _load(args)
    apply_clip(model, args.clip, args.time, args.clip_file)
    apply_rotations(model, args.rot)
    if args.weights is not None and args.colour is not None:
        raise ValueError("--weights and --colour choose the colours both; give one")
    colors = None if args.weights is None else weight_colors(model, args.weights)
    if args.colour == "distortion":   # the local volume change of the method drawn
        colors = distortion_colors(model, args.method)
    elif args.colour == "lbs-vs-dqs":
        colors = method_difference_colors(model)
    w, h = _size(args, (800, 600))
    img = render(model, w, h, method=args.method, show_skeleton=args.skeleton, wireframe=args.wire,
                 shading="flat" if args.flat else "smooth", colors=colors)
    Image.fromarray(img, "RGBA").save(args.output)
    print(f"wrote {args.output} ({w}x{h}, {model.name}, {args.method})")
    return 0


def _render_clip(args: argparse.Namespace) -> int:
    """pyskin render ... -o x.mp4 | x.gif | frames/%04d.png: every frame of a clip, with a bar."""
    video_format(args.output)  # a bad pattern fails before the model loads
    for given, flag in ((args.time is not None, "--time"), (bool(args.rot), "--rot"),
                        (args.weights is not None, "--weights")):
        if given:
            raise ValueError(f"{flag} applies to single images; {args.output} gets every frame of the clip")
    require("tqdm", "pyskin render's progress bar", "tqdm")
    tqdm = importlib.import_module("tqdm").tqdm  # optional (the video extra)

    model = _load(args)
    clip = find_clip(model, args.clip, args.clip_file)
    w, h = _size(args, (640, 480))
    total = len(clip.frame_times(args.fps))
    with tqdm(total=total, unit="frame", desc=Path(args.output).name, file=sys.stderr) as bar:
        def progress(done: int, _total: int) -> None:
            bar.update(done - bar.n)

        try:
            n = export_video(model, clip, args.output, w, h, args.fps, method=args.method,
                             show_skeleton=args.skeleton, wireframe=args.wire,
                             shading="flat" if args.flat else "smooth", progress=progress)
        except KeyboardInterrupt:
            print(f"pyskin render: cancelled; {args.output} removed", file=sys.stderr)
            return 130
    print(f"wrote {args.output} ({n} frames, {w}x{h} at {args.fps:g} fps, clip {clip.name!r}, {args.method})")
    return 0


def _bake(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if out.suffix != ".npz":
        raise ValueError(f"{out}: bake writes an .npz file (positions, times, faces)")
    model = _load(args)
    clip = find_clip(model, args.clip, args.clip_file)
    positions = bake(model, clip, fps=args.fps, method=args.method, threads=args.threads)
    np.savez(out, positions=positions, times=clip.frame_times(args.fps), faces=model.faces)
    print(f"wrote {out} ({len(positions)} frames at {args.fps:g} fps, {model.num_vertices} vertices, clip "
          f"{clip.name!r}, {args.method})")
    return 0


def _batch(args: argparse.Namespace) -> int:
    """pyskin batch: poses (.npy, .zarr or a clip) skinned on Dask into a Zarr group (pyskin.dask.write)."""
    from . import dask as pyskin_dask  # dask is optional (the dask extra): imported only here

    model = _load(args)
    times = None
    if args.clip is not None or args.clip_file is not None:
        if args.poses is not None:
            raise ValueError("give POSES or --clip/--clip-file, not both")
        clip = find_clip(model, args.clip, args.clip_file)
        poses, times = pyskin_dask.clip_poses(model, clip, args.fps, args.chunk)
        what = f"clip {clip.name!r} at {args.fps:g} fps"
    elif args.poses is None:
        raise ValueError("give the poses: a .npy or .zarr file, or --clip NAME / --clip-file FILE")
    else:
        poses, what = pyskin_dask.open_poses(args.poses, args.chunk), args.poses
    n = pyskin_dask.write(model, poses, args.output, method=args.method, normals=args.normals,
                          scheduler=args.scheduler, times=times, attrs={"source": str(what)})
    print(f"wrote {args.output} ({n} poses of {model.num_vertices} vertices from {what}, {args.method}, "
          f"chunks of {args.chunk})")
    return 0


def _fps(text: str) -> float:
    try:
        fps = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected frames per second, got {text!r}") from None
    if not (math.isfinite(fps) and 0 < fps <= 1000):
        raise argparse.ArgumentTypeError(f"fps must be in (0, 1000], got {text!r}")
    return fps


def _convert(args: argparse.Namespace) -> int:
    model = _load(args)
    out = Path(args.output)
    if out.suffix not in GLTF_SUFFIXES:
        raise ValueError(f"{out}: convert writes .gltf or .glb files")
    save_gltf(out, model, clips=model.clips, max_influences=args.max_influences)
    print(f"wrote {out} ({model.num_joints} joints, {model.num_vertices} vertices, {len(model.clips)} clips)")
    return 0


def _weights(args: argparse.Namespace) -> int:
    """pyskin weights MESH.obj SKELETON.skel -o out.attach | pyskin weights in.glb -o out.glb:
    bone heat (pyskin.auto_weights), with a bar on the solves when tqdm is installed. A glTF
    written out keeps its whole scene: each skin's parts get bone heat in that skin's weight
    columns, the parts that follow a node keep theirs (pyskin.autoweights.scene_heat_weights)."""
    from .autoweights import heat_weights, load_unweighted, scene_heat_weights
    from .weights import limit, save_attach

    inputs = [Path(x) for x in args.inputs]
    suffixes = sorted(x.suffix.lower() for x in inputs)
    out = Path(args.output)
    attach = out.suffix.lower() == ".attach"
    if suffixes == [".obj", ".skel"]:
        mesh = next(x for x in inputs if x.suffix.lower() == ".obj")
        skel = next(x for x in inputs if x.suffix.lower() == ".skel")
        model = load_unweighted(mesh, skel)
    elif len(inputs) == 1:
        # An .attach holds one mesh's per-joint weights: from a glTF file, skins[0]'s meshes.
        model = load_model(inputs[0], skin=0 if attach and args.skin is None else args.skin)
    else:
        raise ValueError("expected MESH.obj SKELETON.skel, or one model (a .gltf/.glb file or a model stem)")
    if out.suffix.lower() not in (".attach", *GLTF_SUFFIXES):
        raise ValueError(f"the output must be an .attach, .gltf or .glb file, not {out.name!r}")
    bar = None
    if importlib.util.find_spec("tqdm") is not None:
        bar = importlib.import_module("tqdm").tqdm(unit="step", desc="bone heat", file=sys.stderr, leave=False)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    try:
        if attach:
            r = heat_weights(model, root_weight=False, nearest=args.nearest, threads=args.threads, progress=progress)
            solves, w = [r], r.weights
        else:
            scene = scene_heat_weights(model, nearest=args.nearest, threads=args.threads, progress=progress)
            solves, w = list(scene.skins.values()), scene.weights
    finally:
        if bar is not None:
            bar.close()
    w = w if args.max_influences is None else limit(w, args.max_influences)
    if attach:
        save_attach(out, model, w)
    else:
        save_gltf(out, model.with_weights(w), clips=getattr(model, "clips", None))
    weighed = sum(len(r.weights) for r in solves)
    print(f"wrote {out} ({model.num_vertices} vertices, {weighed} by bone heat in {len(solves)} skin(s), "
          f"{model.num_joints} joints, {sum(r.islands for r in solves)} islands, "
          f"{sum(r.duplicates for r in solves)} duplicate vertices; {sum(r.unseen for r in solves)} see no bone, "
          f"{sum(r.fallback for r in solves)} took their nearest bone; "
          f"{sum(sum(r.seconds.values()) for r in solves):.2f} s)")
    return 0


def _add_model_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", help=model_help())
    p.add_argument("--skin", type=int, default=None, metavar="N",
                   help="only the meshes of this skin of a glTF file (default: the whole default scene)")


def _add_pose_arguments(p: argparse.ArgumentParser) -> None:
    _add_model_argument(p)
    p.add_argument("--clip", metavar="NAME", help="pose by this clip of the file (with --time; default: the first)")
    p.add_argument("--clip-file", metavar="FILE", help="pose by the clip in this pose JSON file (pyskin.save_clip)")
    p.add_argument("--time", type=float, metavar="T", help="the clip's time in seconds (default: its start)")
    p.add_argument("--rot", action="append", type=parse_rotation, default=[], metavar="J=rx,ry,rz",
                   help="rotate joint J by Euler angles in degrees (R = Rx Ry Rz), after the clip; repeatable")
    p.add_argument("--method", choices=METHODS, default=METHODS[0],
                   help=f"skinning method (default {METHODS[0]})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pyskin", description="Pose skeletons and skin meshes (MIT 6.837 SSD).")
    parser.add_argument("--debug", action="store_true",
                        help=f"print a failure's traceback (also {DEBUG_ENVIRONMENT}=1); before or after COMMAND")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("info", help="print counts, bounds, a weight report, clips and what was skipped")
    _add_model_argument(p)
    p.add_argument("--weights", action="store_true",
                   help="also the influences-per-vertex histogram and the vertices no bone reaches")
    p.set_defaults(func=_info)

    p = sub.add_parser("convert", help="write a model (course files or glTF) as .gltf/.glb, with its clips")
    _add_model_argument(p)
    p.add_argument("output", help="output .gltf (+ .bin) or .glb path")
    p.add_argument("--max-influences", type=int, metavar="K",
                   help="keep each vertex's K largest weights, renormalised (4 for viewers that read one set)")
    p.set_defaults(func=_convert)

    p = sub.add_parser("pose", help="pose a model and write the skinned mesh as OBJ")
    _add_pose_arguments(p)
    p.add_argument("-o", "--output", required=True, help="output .obj path")
    p.set_defaults(func=_pose)

    p = sub.add_parser("render", help="render a posed model to a PNG, or a clip to MP4, GIF or PNG frames")
    _add_pose_arguments(p)
    p.add_argument("-o", "--output", required=True,
                   help="output .png path; .mp4, .gif or frames/%%04d.png render every frame of the clip")
    p.add_argument("--size", type=parse_size, default=None, metavar="WxH",
                   help="image size in pixels (default 800x600; 640x480 for a clip)")
    p.add_argument("--width", type=int, metavar="W", help="image width in pixels (overrides --size)")
    p.add_argument("--height", type=int, metavar="H", help="image height in pixels (overrides --size)")
    p.add_argument("--fps", type=_fps, default=30.0, help="frames per second of a clip's video (default 30)")
    p.add_argument("--skeleton", action="store_true", help="draw the skeleton over the mesh")
    p.add_argument("--wire", action="store_true", help="draw the triangle edges")
    p.add_argument("--flat", action="store_true", help="flat shading (one colour per face)")
    p.add_argument("--weights", type=int, metavar="J", help="colour by the weights of joint J")
    p.add_argument("--colour", choices=["distortion", "lbs-vs-dqs"],
                   help="colour by the local volume change of --method (blue lost, red gained, +-50%%), or by "
                        "how far apart LBS and DQS put each vertex (up to 2%% of the size)")
    p.set_defaults(func=_render)

    p = sub.add_parser("compare", help="LBS against DQS in a pose: each one's edge, area and volume distortion")
    _add_pose_arguments(p)
    p.set_defaults(func=_compare)

    p = sub.add_parser("bake", help="skin every frame of a clip and write them to an .npz file")
    _add_model_argument(p)
    p.add_argument("--clip", metavar="NAME", help="which clip of the file (default: the first)")
    p.add_argument("--clip-file", metavar="FILE", help="the clip in this pose JSON file (pyskin.save_clip)")
    p.add_argument("--fps", type=_fps, default=30.0, help="frames per second (default 30)")
    p.add_argument("--method", choices=METHODS, default=METHODS[0], help=f"skinning method (default {METHODS[0]})")
    p.add_argument("--threads", type=int, metavar="N", help="skinning threads (default: one per core)")
    p.add_argument("-o", "--output", required=True, help="output .npz: positions (N, V, 3), times (N,), faces")
    p.set_defaults(func=_bake)

    p = sub.add_parser("batch", help="skin many poses on Dask into a Zarr group, chunk by chunk (the dask extra)")
    _add_model_argument(p)
    p.add_argument("poses", nargs="?", help="(N, J, 3) radians or (N, J, 4, 4) local transforms: .npy or .zarr")
    p.add_argument("--clip", metavar="NAME", help="the frames of this clip of the file instead of POSES")
    p.add_argument("--clip-file", metavar="FILE", help="the frames of the clip in this pose JSON file")
    p.add_argument("--fps", type=_fps, default=30.0, help="frames per second of a clip (default 30)")
    p.add_argument("-o", "--output", required=True, help="output .zarr group: positions (N, V, 3), faces, times")
    p.add_argument("--scheduler", default="threads", metavar="threads|processes|ADDRESS",
                   help="dask's threads or processes, or a dask.distributed scheduler address (default threads)")
    p.add_argument("--chunk", type=int, default=256, metavar="N", help="poses per chunk (default 256)")
    p.add_argument("--method", choices=METHODS, default=METHODS[0], help=f"skinning method (default {METHODS[0]})")
    p.add_argument("--normals", action="store_true", help="also write the skinned normals")
    p.set_defaults(func=_batch)
    p = sub.add_parser("weights", help="compute automatic weights (bone heat) for a mesh and skeleton")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="MESH.obj SKELETON.skel, or one model (" + model_help() + ")")
    p.add_argument("-o", "--output", required=True,
                   help="output .attach (joints 1..J-1, the root unweighted) or .gltf/.glb (the model with them)")
    p.add_argument("--skin", type=int, default=None, metavar="N",
                   help="only the meshes of this skin of a glTF file (default: the whole default scene)")
    p.add_argument("--max-influences", type=int, metavar="K", help="keep each vertex's K largest weights")
    p.add_argument("--nearest", choices=["visible", "any"], default="visible",
                   help="the nearest visible bone (the paper, default) or Pinocchio's nearest bone if visible")
    p.add_argument("--threads", type=int, metavar="N", help="visibility threads (default: one per core)")
    p.set_defaults(func=_weights)
    for command in sub.choices.values():  # SUPPRESS: the command's default must not undo "pyskin --debug COMMAND"
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help=f"print a failure's traceback (also {DEBUG_ENVIRONMENT}=1)")
    return parser


EXIT_FAILURE = 2
"""The exit code of a command that failed (argparse's for a bad command line too)."""
DEBUG_ENVIRONMENT = "PYSKIN_DEBUG"
"""Set to 1 (as --debug does) to print a failure's traceback rather than its one line."""
# The failures a user causes (a bad file or argument, a missing extra, too little memory, ^C):
# their message is the whole story. Anything else is a bug in pyskin and says so.
_USER_FAILURES = (OSError, ValueError, IndexError, ImportError, MemoryError, KeyboardInterrupt)


def _debug(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "debug", False)) or os.environ.get(DEBUG_ENVIRONMENT, "") not in ("", "0")


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run one command; 0 on success. A failure is one line on stderr and exit code 2
    (EXIT_FAILURE), or its traceback with --debug or PYSKIN_DEBUG=1."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (Exception, KeyboardInterrupt) as e:  # ParseError is a ValueError
        if _debug(args):
            traceback.print_exc()
        elif isinstance(e, KeyboardInterrupt):
            print(f"pyskin {args.command}: interrupted", file=sys.stderr)
        elif isinstance(e, MemoryError):
            print(f"pyskin {args.command}: error: out of memory: {e or 'an allocation failed'}", file=sys.stderr)
        elif isinstance(e, _USER_FAILURES):
            print(f"pyskin {args.command}: error: {e}", file=sys.stderr)
        else:
            print(f"pyskin {args.command}: internal error: {type(e).__name__}: {e} (run with --debug, or "
                  f"{DEBUG_ENVIRONMENT}=1, for the traceback)", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
