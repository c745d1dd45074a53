"""Write a model (and clips) as glTF 2.0: .glb, or .gltf with a .bin beside it, by suffix.

One node per joint (names, TRS decomposed from the rest local transforms, or a matrix where a
transform is not translation @ rotation @ positive scale), one skin with inverse bind
matrices, one mesh node (POSITION, NORMAL (the file's normals where the model was read with
them), TEXCOORD_0 when the model has texcoords, as many JOINTS_n / WEIGHTS_n sets as the
weights need; one TRIANGLES primitive per material, all on those accessors; each material's
base colour factor and texture, embedded as PNG), and each clip as an animation: a joint's
own tracks as they are where that is exact (STEP and CUBICSPLINE kept), else LINEAR
translation / rotation / scale channels sampled at the clip's key times.
"""
from __future__ import annotations

import io
import json
import os
import struct
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ..clip import Clip, decompose_trs
from .container import CHUNK_BIN, CHUNK_JSON, GLB_MAGIC

__all__ = ["save_gltf"]

ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
FLOAT, UBYTE, USHORT, UINT = 5126, 5121, 5123, 5125


class _Packer:
    def __init__(self) -> None:
        self.data = bytearray()
        self.views: List[Dict[str, Any]] = []
        self.accessors: List[Dict[str, Any]] = []

    def add(self, arr: np.ndarray, ctype: int, kind: str, target: Optional[int] = None, minmax: bool = False) -> int:
        arr = np.ascontiguousarray(arr)
        self.data += b"\0" * (-len(self.data) % 4)
        view: Dict[str, Any] = {"buffer": 0, "byteOffset": len(self.data), "byteLength": arr.nbytes}
        if target is not None:
            view["target"] = target
        self.data += arr.tobytes()
        self.views.append(view)
        count = arr.shape[0]
        acc: Dict[str, Any] = {"bufferView": len(self.views) - 1, "componentType": ctype, "count": count,
                               "type": kind}
        if minmax:
            flat = arr.reshape(count, -1)
            acc["min"] = [float(x) if ctype == FLOAT else int(x) for x in flat.min(0)]
            acc["max"] = [float(x) if ctype == FLOAT else int(x) for x in flat.max(0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _node_transform(m: np.ndarray) -> Dict[str, Any]:
    parts = decompose_trs(m)
    if parts is None:
        return {"matrix": [float(x) for x in np.asarray(m, np.float64).T.ravel()]}
    t, q, s = parts
    out: Dict[str, Any] = {}
    if np.any(t != 0):
        out["translation"] = [float(x) for x in t]
    if np.abs(q - [0, 0, 0, 1]).max() > 0:
        out["rotation"] = [float(x) for x in q]
    if np.abs(s - 1).max() > 1e-7:
        out["scale"] = [float(x) for x in s]
    return out


def _unique_names(names: Sequence[str]) -> List[str]:
    out: List[str] = []
    taken = set()
    for name in names:
        n, k = str(name), 1
        while n in taken:
            n, k = f"{name}.{k}", k + 1
        taken.add(n)
        out.append(n)
    return out


def _influence_sets(model, max_influences: Optional[int]):
    """(V, 4n) joint indices and float32 weights, the largest first, padded with weight 0."""
    csr = model.weights_sparse()
    offsets = np.asarray(csr[0], np.int64)
    joints, weights = np.asarray(csr[1], np.int64), np.asarray(csr[2], np.float64)
    v = len(offsets) - 1
    counts = np.diff(offsets)
    k = int(counts.max(initial=1))
    rows = np.repeat(np.arange(v), counts)
    slot = np.arange(len(joints)) - np.repeat(offsets[:-1], counts)
    j = np.zeros((v, k), np.int64)
    w = np.zeros((v, k), np.float64)
    j[rows, slot], w[rows, slot] = joints, weights
    order = np.argsort(-w, axis=1, kind="stable")
    j, w = np.take_along_axis(j, order, 1), np.take_along_axis(w, order, 1)
    if max_influences is not None:
        if max_influences < 1:
            raise ValueError(f"max_influences must be >= 1, not {max_influences}")
        if k > max_influences:
            j, w = j[:, :max_influences], w[:, :max_influences]
            w = w / w.sum(1, keepdims=True)
            k = max_influences
    width = 4 * -(-k // 4)
    j = np.pad(j, ((0, 0), (0, width - k)))
    w = np.pad(w, ((0, 0), (0, width - k)))
    j[w == 0] = 0
    return j, w.astype(np.float32)


def _raw_joints(clip: Clip, rest: np.ndarray) -> Dict[int, List[Any]]:
    """{joint: its tracks} for the joints whose own tracks can be written as they are: nothing
    folded before the joint's TRS (clip.prefix is identity), the TRS the clip takes for paths
    without a track equal to what the node will hold (rest decomposed), and one track per path
    (glTF allows one channel per node and path). Those keep STEP and CUBICSPLINE exactly."""
    tracks = getattr(clip, "tracks", None)
    prefix = getattr(clip, "prefix", None)
    rest_trs = getattr(clip, "rest_trs", None)
    if tracks is None or prefix is None or rest_trs is None:
        return {}
    by_joint: Dict[int, List[Any]] = {}
    for tr in tracks:
        by_joint.setdefault(int(tr.joint), []).append(tr)
    raw = {}
    for j, own in by_joint.items():
        if len({tr.path for tr in own}) != len(own) or not np.allclose(prefix[j], np.eye(4), atol=1e-12):
            continue
        parts = decompose_trs(rest[j])
        if parts is None:
            continue
        t, q, sc = parts
        if (np.allclose(t, rest_trs[0][j], atol=1e-9) and np.allclose(sc, rest_trs[2][j], atol=1e-9)
                and abs(abs(float(np.dot(q, rest_trs[1][j]))) - 1.0) < 1e-9):
            raw[j] = own
    return raw


def _clip_channels(packer: _Packer, clip: Clip, rest: np.ndarray, node_of: List[int], index: int) -> Dict[str, Any]:
    """The animation of a clip. Joints whose tracks can be written as they are (_raw_joints: a
    glTF clip's, or one built from arrays) keep their key times, values and interpolation; the
    others (joints with something folded before them, such as an Armature's transform, or
    Euler-keyed clips from Clip.from_poses) are sampled at the clip's key times and written
    LINEAR, exact at the keys and, for rotations about a fixed rest, between them too."""
    times = clip.times() if hasattr(clip, "times") else np.array([clip.start, clip.end])
    times = np.unique(np.asarray(times, np.float64))
    mats = np.stack([clip.sample(t) for t in times])
    if mats.shape[1:] != rest.shape:
        raise ValueError(f"clips[{index}] samples {mats.shape[1:]} transforms; the model has {rest.shape}")
    raw = _raw_joints(clip, rest)
    time_accessors: Dict[bytes, int] = {}

    def time_accessor(ts: np.ndarray) -> int:
        key = np.asarray(ts, np.float32).tobytes()
        if key not in time_accessors:
            time_accessors[key] = packer.add(np.asarray(ts, np.float32), FLOAT, "SCALAR", minmax=True)
        return time_accessors[key]

    samplers: List[Dict[str, Any]] = []
    channels: List[Dict[str, Any]] = []

    def channel(j: int, path: str, input_acc: int, values: np.ndarray, interpolation: str) -> None:
        kind = "VEC4" if path == "rotation" else "VEC3"
        out = packer.add(values.astype(np.float32), FLOAT, kind)
        samplers.append({"input": input_acc, "output": out, "interpolation": interpolation})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node_of[j], "path": path}})

    for j in range(rest.shape[0]):
        if j in raw:
            for tr in raw[j]:
                values = tr.values.reshape(-1, tr.values.shape[-1])  # CUBICSPLINE: in, value, out per key
                channel(j, tr.path, time_accessor(tr.times), values, tr.interpolation)
            continue
        if np.abs(mats[:, j] - rest[j]).max() == 0:
            continue
        trs = np.zeros((len(times), 10))
        for k in range(len(times)):
            parts = decompose_trs(mats[k, j])
            if parts is None:
                raise ValueError(f"clips[{index}] joint {j} at t={times[k]:g} is not translation @ rotation @ "
                                 "positive scale; glTF channels cannot hold it")
            trs[k, :3], trs[k, 3:7], trs[k, 7:] = parts
            if k and np.dot(trs[k - 1, 3:7], trs[k, 3:7]) < 0:  # one hemisphere: slerp goes the short way
                trs[k, 3:7] *= -1
        for path, cols in (("translation", slice(0, 3)), ("rotation", slice(3, 7)), ("scale", slice(7, 10))):
            channel(j, path, time_accessor(times), trs[:, cols], "LINEAR")
    if not channels:  # a clip that moves nothing still needs a channel: the root's rest translation
        channel(0, "translation", time_accessor(times), np.tile(rest[0][:3, 3], (len(times), 1)), "LINEAR")
    return {"name": clip.name, "samplers": samplers, "channels": channels}


def _materials(packer: _Packer, looks: Sequence[Dict[str, Any]], has_texcoords: bool,
               skip_plain: bool = False) -> Optional[Dict[str, Any]]:
    """The materials/textures/samplers/images of base colours (dicts with base_color_factor and
    base_color_texture, each texture a PNG in the buffer); None when skip_plain and the only
    look has neither. Metallic 0: pyskin shades diffuse, and glTF's default metallicFactor of
    1 would make other viewers draw metal."""
    first = looks[0]
    if skip_plain and len(looks) == 1 and (first.get("base_color_texture") is None or not has_texcoords) and (
            first.get("base_color_factor") is None or np.array_equal(first["base_color_factor"], np.ones(4))):
        return None
    out: Dict[str, Any] = {"materials": [], "textures": [], "images": [], "samplers": []}
    for k, look in enumerate(looks):
        pbr: Dict[str, Any] = {"metallicFactor": 0.0}
        factor, texture = look.get("base_color_factor"), look.get("base_color_texture")
        if factor is not None:
            pbr["baseColorFactor"] = [float(x) for x in factor]
        if texture is not None and has_texcoords:
            pbr["baseColorTexture"] = {"index": len(out["textures"])}
            sampler = {"magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 10497}
            sampler.update({k: int(v) for k, v in (look.get("base_color_sampler") or {}).items()
                            if k in ("magFilter", "wrapS", "wrapT")})
            if sampler["magFilter"] == 9728:
                sampler["minFilter"] = 9728
            out["textures"].append({"source": len(out["images"]), "sampler": len(out["samplers"])})
            out["samplers"].append(sampler)
            out["images"].append({"bufferView": _png_view(packer, texture), "mimeType": "image/png"})
        out["materials"].append({"name": str(look.get("name") or f"material{k}"), "pbrMetallicRoughness": pbr})
    if not out["textures"]:
        del out["textures"], out["images"], out["samplers"]
    return out


def _png_view(packer: _Packer, texture) -> int:
    """A bufferView holding texture ((H, W, 4) uint8) encoded as PNG."""
    rgba = np.asarray(texture)
    if rgba.dtype != np.uint8 or rgba.ndim != 3 or rgba.shape[2] != 4 or 0 in rgba.shape:
        raise ValueError(f"base_color_texture must be (H, W, 4) uint8, not {rgba.shape} {rgba.dtype}")
    try:
        from PIL import Image
    except ImportError:
        raise ImportError("writing a base colour texture needs Pillow: pip install pillow") from None
    png = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgba), "RGBA").save(png, "PNG")
    packer.data += b"\0" * (-len(packer.data) % 4)
    packer.views.append({"buffer": 0, "byteOffset": len(packer.data), "byteLength": len(png.getvalue())})
    packer.data += png.getvalue()
    return len(packer.views) - 1


def save_gltf(path, model, clips: Optional[Sequence[Clip]] = None, max_influences: Optional[int] = None) -> Path:
    """Write model (pyskin or pyskin.reference Model) and clips to path (.glb or .gltf + .bin).

    max_influences: keep the largest weights of each vertex and renormalise (glTF viewers often
    read only JOINTS_0 / WEIGHTS_0: max_influences=4); None writes every influence (ceil(k / 4)
    sets). A clip keeps its own tracks (STEP, LINEAR, CUBICSPLINE) where they can be written as they
    are, else is sampled at its key times and written LINEAR. Returns the path written.
    """
    p = Path(os.fspath(path))
    suffix = p.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ValueError(f"save_gltf writes .glb or .gltf, not {p.suffix!r}")
    if not model.num_vertices:  # a BVH skeleton: pyskin's glTF files are skins, and a skin needs a mesh
        raise ValueError("save_gltf writes skinned meshes, and this model has no mesh (V = 0, a skeleton such as "
                         "a BVH file gives); write its motion with pyskin.save_bvh")
    columns = np.asarray(getattr(model, "columns", np.arange(len(model.parents))))
    if len(columns) != len(model.parents) or not np.array_equal(columns, np.arange(len(columns))):
        # Several skins, or meshes that follow nodes: one skin of one column per joint cannot say it.
        raise ValueError(f"save_gltf writes one skin with one weight column per joint; this model has "
                         f"{len(columns)} weight columns over {len(model.parents)} joints (a scene of several "
                         f"skins or of meshes that follow nodes: model.parts), which it cannot write yet; load "
                         f"the file with skin=N to write one skin's meshes")
    if getattr(model, "num_morph_targets", 0):  # refused rather than written without them
        raise ValueError(f"save_gltf cannot write morph targets yet, and this model has "
                         f"{model.num_morph_targets} ({', '.join(model.morph_names[:3])}"
                         f"{', ...' if model.num_morph_targets > 3 else ''})")
    rest_fn = getattr(model, "rest_local_transforms", None)
    rest = np.asarray(rest_fn() if callable(rest_fn) else model.rest_local, np.float64)
    parents = np.asarray(model.parents, np.int64)
    num = len(parents)
    ibm = getattr(model, "inverse_bind", None)
    ibm = np.asarray(ibm() if callable(ibm) else ibm if ibm is not None else model.bind_world_to_joint(), np.float64)
    names = _unique_names(list(getattr(model, "joint_names", None) or [f"joint{j}" for j in range(num)]))
    packer = _Packer()
    verts = np.asarray(model.bind_vertices, np.float32)
    # The file's own normals where the model came with them (hard edges, authored shading),
    # else the bind mesh's area-weighted ones.
    file_normals = getattr(model, "file_normals", None)
    normals = np.array(model.bind_normals if file_normals is None else file_normals, np.float32)
    length = np.linalg.norm(normals, axis=1)
    normals[~(length > 0)] = [0, 0, 1]  # glTF normals are unit vectors; unused vertices get +z
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    faces = np.asarray(model.faces, np.int64)
    attrs: Dict[str, int] = {
        "POSITION": packer.add(verts, FLOAT, "VEC3", ARRAY_BUFFER, minmax=True),
        "NORMAL": packer.add(normals, FLOAT, "VEC3", ARRAY_BUFFER),
    }
    texcoords = getattr(model, "texcoords", None)
    if texcoords is not None:
        attrs["TEXCOORD_0"] = packer.add(np.asarray(texcoords, np.float32), FLOAT, "VEC2", ARRAY_BUFFER)
    j, w = _influence_sets(model, max_influences)
    jtype, jdtype = (UBYTE, np.uint8) if num <= 256 else (USHORT, np.uint16)
    for n in range(j.shape[1] // 4):
        attrs[f"JOINTS_{n}"] = packer.add(j[:, 4 * n: 4 * n + 4].astype(jdtype), jtype, "VEC4", ARRAY_BUFFER)
        attrs[f"WEIGHTS_{n}"] = packer.add(w[:, 4 * n: 4 * n + 4], FLOAT, "VEC4", ARRAY_BUFFER)
    prims: List[Dict[str, Any]] = []
    face_materials = getattr(model, "face_materials", None)
    looks = getattr(model, "materials", None)
    if face_materials is not None and looks:
        # One primitive per material, all naming the same vertex accessors (readers share them).
        ids = np.asarray(face_materials)
        parts = [(faces[ids == k], k) for k in range(len(looks))]
        parts = [(f, k) for f, k in parts if len(f)]
    else:
        looks, parts = None, [(faces, 0)]
    itype, idtype = (USHORT, np.uint16) if len(verts) < 65535 else (UINT, np.uint32)
    for part, _ in parts:
        prim: Dict[str, Any] = {"attributes": attrs, "mode": 4}
        if len(part):
            prim["indices"] = packer.add(part.reshape(-1).astype(idtype), itype, "SCALAR", ELEMENT_ARRAY_BUFFER)
        else:
            prim["mode"] = 0  # no triangles: points, which readers skip
        prims.append(prim)
    if looks is not None:
        material = _materials(packer, looks, texcoords is not None)
        for prim, (_, k) in zip(prims, parts):
            prim["material"] = k
    else:
        material = _materials(packer, [{"base_color_factor": getattr(model, "base_color_factor", None),
                                        "base_color_texture": getattr(model, "base_color_texture", None),
                                        "base_color_sampler": getattr(model, "base_color_sampler", None)}],
                              texcoords is not None, skip_plain=True)
        if material is not None:
            prims[0]["material"] = 0
    node_of = [1 + k for k in range(num)]
    nodes: List[Dict[str, Any]] = [{"name": getattr(model, "name", "model"), "mesh": 0, "skin": 0}]
    for k in range(num):
        node: Dict[str, Any] = {"name": names[k], **_node_transform(rest[k])}
        children = [node_of[c] for c in range(num) if parents[c] == k]
        if children:
            node["children"] = children
        nodes.append(node)
    ibm_acc = packer.add(np.transpose(ibm, (0, 2, 1)).astype(np.float32), FLOAT, "MAT4")
    doc: Dict[str, Any] = {
        "asset": {"version": "2.0", "generator": "pyskin"},
        "scene": 0,
        "scenes": [{"nodes": [0] + [node_of[k] for k in range(num) if parents[k] < 0]}],
        "nodes": nodes,
        "meshes": [{"name": getattr(model, "name", "model"), "primitives": prims}],
        "skins": [{"joints": node_of, "inverseBindMatrices": ibm_acc}],
    }
    if material is not None:
        doc.update(material)
    animations = [_clip_channels(packer, c, rest, node_of, i) for i, c in enumerate(clips or [])]
    if animations:
        doc["animations"] = animations
    doc["accessors"] = packer.accessors
    doc["bufferViews"] = packer.views
    data = bytes(packer.data) + b"\0" * (-len(packer.data) % 4)
    doc["buffers"] = [{"byteLength": len(data)}]
    if suffix == ".gltf":
        bin_path = p.with_suffix(".bin")
        doc["buffers"][0]["uri"] = bin_path.name
        bin_path.write_bytes(data)
        p.write_text(json.dumps(doc, indent=1))
        return p
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), CHUNK_JSON) + text + struct.pack("<II", len(data), CHUNK_BIN) + data
    p.write_bytes(struct.pack("<4sII", GLB_MAGIC, 2, 12 + len(body)) + body)
    return p
