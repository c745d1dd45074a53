"""Write a model (and clips) as glTF 2.0: .glb, or .gltf with a .bin beside it, by suffix.

The whole scene, as the reader reads it back (docs/conventions.md, "glTF scenes and parts";
layout.py decides the meshes and skins):
- One node per joint (names, TRS decomposed from the rest local transforms, or a matrix where a
  transform is not translation @ rotation @ positive scale), the mesh nodes first, in the order
  of model.parts.
- Each mesh (consecutive parts "X", "X/1", ... of one node) with one TRIANGLES primitive per
  part: POSITION, NORMAL (the file's normals where the model was read with them), TEXCOORD_0
  when the model has texcoords, its material (the part's glTF index; base colour factor and
  texture, embedded as PNG). A skinned mesh sits on a node of its own (or its joint's) with its
  skin: a run of the model's weight columns, their inverse bind matrices, as many JOINTS_n /
  WEIGHTS_n sets as the weights need. A mesh that follows a node (on a joint, under a plain
  node, static) sits on that joint's node, its vertices in the node's rest space.
- Morph targets: each mesh's POSITION / NORMAL deltas (sparse accessors where smaller),
  mesh.weights the model's morph_weights, extras.targetNames.
- Each clip as an animation: a joint's own tracks as they are where that is exact (STEP and
  CUBICSPLINE kept), else LINEAR translation / rotation / scale channels sampled at the clip's
  key times; its weights tracks as weights channels of the mesh nodes (as they are where a
  track sets exactly one mesh's targets, else sampled at their keys).
A model without parts (made from arrays, or course files) is one skinned mesh, as before.
"""
from __future__ import annotations

import functools
import io
import json
import os
import struct
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..clip import Clip, decompose_trs
from ..part import Part
from .container import CHUNK_BIN, CHUNK_JSON, GLB_MAGIC
from .layout import scene_layout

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


def _clip_channels(packer: _Packer, clip: Clip, rest: np.ndarray, node_of: List[int], index: int,
                   weights=None) -> Dict[str, Any]:
    """The animation of a clip. Joints whose tracks can be written as they are (_raw_joints: a
    glTF clip's, or one built from arrays) keep their key times, values and interpolation; the
    others (joints with something folded before them, such as an Armature's transform, or
    Euler-keyed clips from Clip.from_poses) are sampled at the clip's key times and written
    LINEAR, exact at the keys and, for rotations about a fixed rest, between them too. weights:
    None, or a function of the time accessor maker giving the weights (samplers, channels)."""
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
    if weights is not None:  # the weights channels (_weights_channels), on the same time accessors
        more_samplers, more_channels = weights(time_accessor)
        for n, ch in enumerate(more_channels):
            ch["sampler"] = len(samplers) + n
        samplers += more_samplers
        channels += more_channels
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


def _cofactor(a: np.ndarray) -> np.ndarray:
    """cof(A) = det(A) A^-T of a 3x3, as columns cross(a1, a2), cross(a2, a0), cross(a0, a1)."""
    return np.stack([np.cross(a[:, 1], a[:, 2]), np.cross(a[:, 2], a[:, 0]), np.cross(a[:, 0], a[:, 1])], axis=1)


def _unit_normals(normals: np.ndarray) -> np.ndarray:
    normals = np.array(normals, np.float32)
    length = np.linalg.norm(normals, axis=1)
    normals[~(length > 0)] = [0, 0, 1]  # glTF normals are unit vectors; unused vertices get +z
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals


def _delta_accessor(packer: _Packer, deltas: np.ndarray, minmax: bool) -> int:
    """(count, 3) float32 deltas as an accessor: sparse (indices and values of the non-zero rows
    over zeros, sec. 3.6.2.3) where that is smaller, an accessor of zeros (no bufferView) for
    none, else dense."""
    deltas = np.ascontiguousarray(deltas, np.float32)
    count = len(deltas)
    rows = np.flatnonzero((deltas != 0).any(axis=1))
    if 4 + 16 * len(rows) >= 12 * count:
        return packer.add(deltas, FLOAT, "VEC3", minmax=minmax)
    acc: Dict[str, Any] = {"componentType": FLOAT, "count": count, "type": "VEC3"}
    if minmax:
        acc["min"] = [float(x) for x in deltas.min(0)]
        acc["max"] = [float(x) for x in deltas.max(0)]
    if len(rows):
        itype, idtype = (USHORT, np.uint16) if count <= 65535 else (UINT, np.uint32)
        views = []
        for arr in (rows.astype(idtype), deltas[rows]):
            packer.data += b"\0" * (-len(packer.data) % 4)
            packer.views.append({"buffer": 0, "byteOffset": len(packer.data), "byteLength": arr.nbytes})
            packer.data += arr.tobytes()
            views.append(len(packer.views) - 1)
        acc["sparse"] = {"count": len(rows), "indices": {"bufferView": views[0], "componentType": itype},
                         "values": {"bufferView": views[1]}}
    packer.accessors.append(acc)
    return len(packer.accessors) - 1


def _morph_blocks(model, groups, vertex_group: np.ndarray) -> List[Tuple[int, int]]:
    """Each group's targets (first, count): a glTF mesh owns its targets, so each target goes to
    the mesh whose vertices it moves (one without deltas: the mesh its name starts with, else the
    one before), and the meshes' targets must follow one another in the model's order."""
    K = int(getattr(model, "num_morph_targets", 0))
    blocks = [(0, 0)] * len(groups)
    if not K:
        return blocks
    offsets, verts = (np.asarray(a, np.int64) for a in model.morph_targets()[:2])
    names = list(model.morph_names)
    owner: List[int] = []
    for k in range(K):
        touched = np.unique(vertex_group[verts[offsets[k]: offsets[k + 1]]])
        if len(touched) > 1:
            raise ValueError(f"morph target {k} ({names[k]!r}) moves vertices of meshes {groups[touched[0]].name!r} "
                             f"and {groups[touched[1]].name!r}; a glTF morph target belongs to one mesh")
        if len(touched):
            owner.append(int(touched[0]))
            continue
        named = [g for g, grp in enumerate(groups) if names[k].startswith(f"{grp.name}/")]
        owner.append(named[0] if named else owner[-1] if owner else 0)
    if any(b < a for a, b in zip(owner, owner[1:])):
        raise ValueError("the model's morph targets are not ordered mesh by mesh (glTF gives each mesh its "
                         "targets, and the reader concatenates them in mesh order); cannot write them")
    for g in set(owner):
        ks = [k for k in range(K) if owner[k] == g]
        blocks[g] = (ks[0], len(ks))
    return blocks


def _weights_channels(packer: _Packer, clip: Clip, blocks: List[Tuple[int, int]], mesh_nodes: List[int],
                      defaults: np.ndarray, time_accessor, *, index: int):
    """(samplers, channels) of a clip's weights tracks, one channel per mesh node with targets
    that a track sets (or whose clip defaults differ from the mesh's weights). A track covering
    exactly one mesh's targets is written as it is (times, values, STEP / LINEAR / CUBICSPLINE);
    otherwise the mesh's weights are sampled at the union of its tracks' key times (STEP when
    all of them are STEP, else LINEAR: exact for STEP and LINEAR tracks)."""
    samplers: List[Dict[str, Any]] = []
    channels: List[Dict[str, Any]] = []
    tracks = list(getattr(clip, "weight_tracks", ()))
    K = int(sum(n for _, n in blocks))
    if not K or (not tracks and getattr(clip, "num_morph_targets", 0) != K):
        return samplers, channels
    if getattr(clip, "num_morph_targets", 0) != K:
        raise ValueError(f"clips[{index}] animates {clip.num_morph_targets} morph targets; the model has {K}")
    clip_defaults = np.asarray(clip.morph_defaults, np.float64)
    for g, (first, count) in enumerate(blocks):
        if not count:
            continue
        mine = [tr for tr in tracks if tr.first < first + count and tr.first + tr.width > first]
        if not mine and np.array_equal(clip_defaults[first: first + count].astype(np.float32),
                                       defaults[first: first + count]):
            continue
        if len(mine) == 1 and (mine[0].first, mine[0].width) == (first, count):
            tr = mine[0]
            times, values, interpolation = tr.times, tr.values, tr.interpolation
        else:
            times = np.unique(np.concatenate([tr.times for tr in mine])) if mine else np.array([clip.start])
            values = np.stack([clip.sample_morph_weights(float(t))[first: first + count] for t in times])
            interpolation = "STEP" if all(tr.interpolation == "STEP" for tr in mine) else "LINEAR"
        out = packer.add(np.asarray(values, np.float32).reshape(-1), FLOAT, "SCALAR")
        samplers.append({"input": time_accessor(times), "output": out, "interpolation": interpolation})
        channels.append({"sampler": -1, "target": {"node": mesh_nodes[g], "path": "weights"}})
    return samplers, channels


def _is_plain(look: Dict[str, Any], has_texcoords: bool) -> bool:
    factor, texture = look.get("base_color_factor"), look.get("base_color_texture")
    return (texture is None or not has_texcoords) and (factor is None or np.array_equal(factor, np.ones(4)))


def _part_materials(model, parts: List[Part], has_texcoords: bool) -> Tuple[List[Dict[str, Any]],
                                                                             List[Optional[int]]]:
    """(the file's materials, each part's material index): a part keeps its glTF material index
    (indices no part uses get a plain material, so the others keep theirs), with its faces'
    look; a part without one gets none, or a new index when the model's look is not plain."""
    face_materials = getattr(model, "face_materials", None)
    looks = getattr(model, "materials", None)
    if face_materials is None or not looks:
        looks = [{"base_color_factor": getattr(model, "base_color_factor", None),
                  "base_color_texture": getattr(model, "base_color_texture", None),
                  "base_color_sampler": getattr(model, "base_color_sampler", None)}]
        face_materials = None
    look_of = [0 if face_materials is None or p.faces[1] <= p.faces[0] else int(face_materials[p.faces[0]])
               for p in parts]
    by_index: Dict[int, int] = {}
    for p, look in zip(parts, look_of):
        if p.material is not None:
            by_index.setdefault(int(p.material), look)
    extra: Dict[int, int] = {}
    index: List[Optional[int]] = []
    for p, look in zip(parts, look_of):
        if p.material is not None:
            index.append(int(p.material))
        elif _is_plain(looks[look], has_texcoords):
            index.append(None)
        else:
            if look not in extra:
                extra[look] = max([*by_index, *extra.values()], default=-1) + 1
                by_index[extra[look]] = look
            index.append(extra[look])
    size = max(by_index, default=-1) + 1
    out = [dict(looks[by_index[k]]) if k in by_index else {"name": f"material{k}"} for k in range(size)]
    for k, entry in enumerate(out):
        if k in by_index and not looks[by_index[k]].get("name"):
            entry["name"] = f"material{k}"
    return out, index


class _VertexArrays:
    """The model's per-vertex arrays, written range by range: a mesh's vertex attributes and its
    morph targets (in its node's rest space for a mesh that follows a node: local = IBM_c)."""

    def __init__(self, verts, normals, texcoords, joints, weights, layout, morph_model) -> None:
        self.verts, self.normals, self.texcoords = verts, normals, texcoords
        self.joints, self.weights, self.layout = joints, weights, layout
        if morph_model is not None:
            off, vert, self.dp, self.dn = (np.asarray(a) for a in morph_model.morph_targets())
            self.offsets, self.vertices = off.astype(np.int64), vert.astype(np.int64)

    def attributes(self, packer: _Packer, lo: int, hi: int, local: Optional[np.ndarray],
                   skin: Optional[int]) -> Dict[str, int]:
        """POSITION, NORMAL, TEXCOORD_0 and, for a skinned mesh, JOINTS_n / WEIGHTS_n (indices into
        its skin's joints; as many sets as its vertices need) of vertices lo .. hi."""
        pos, nrm = self.verts[lo:hi], self.normals[lo:hi]
        if local is not None:  # a mesh that follows its node: in the node's rest space
            pos = (pos.astype(np.float64) @ local[:3, :3].T + local[:3, 3]).astype(np.float32)
            nrm = (nrm.astype(np.float64) @ _cofactor(local[:3, :3]).T).astype(np.float32)
        attrs: Dict[str, int] = {
            "POSITION": packer.add(np.ascontiguousarray(pos), FLOAT, "VEC3", ARRAY_BUFFER, minmax=True),
            "NORMAL": packer.add(_unit_normals(nrm), FLOAT, "VEC3", ARRAY_BUFFER),
        }
        if self.texcoords is not None:
            attrs["TEXCOORD_0"] = packer.add(np.asarray(self.texcoords, np.float32)[lo:hi], FLOAT, "VEC2", ARRAY_BUFFER)
        if skin is not None:
            j, w = self.joints[lo:hi], self.weights[lo:hi]
            sets = max(1, -(-int((w > 0).sum(1).max(initial=1)) // 4))
            j, w = j[:, :4 * sets], w[:, :4 * sets]
            slot = self.layout.column_slot[j]
            if ((slot < 0) & (w > 0)).any():
                raise ValueError(f"vertices {lo}..{hi} of skin {skin} weigh a weight column outside the skin")
            slot[w == 0] = 0
            jtype, jdtype = (UBYTE, np.uint8) if len(self.layout.skins[skin]) <= 256 else (USHORT, np.uint16)
            for n in range(sets):
                attrs[f"JOINTS_{n}"] = packer.add(slot[:, 4 * n: 4 * n + 4].astype(jdtype), jtype, "VEC4",
                                                  ARRAY_BUFFER)
                attrs[f"WEIGHTS_{n}"] = packer.add(np.ascontiguousarray(w[:, 4 * n: 4 * n + 4]), FLOAT, "VEC4",
                                                   ARRAY_BUFFER)
        return attrs

    def targets(self, packer: _Packer, lo: int, hi: int, local: Optional[np.ndarray], first: int,
                count: int) -> List[Dict[str, int]]:
        """The primitive targets (POSITION, and NORMAL where non-zero) of targets first ..
        first + count over vertices lo .. hi."""
        out: List[Dict[str, int]] = []
        for k in range(first, first + count):
            a, b = self.offsets[k], self.offsets[k + 1]
            rows = self.vertices[a:b]
            inside = (rows >= lo) & (rows < hi)
            dp = np.zeros((hi - lo, 3))
            dn = np.zeros((hi - lo, 3))
            dp[rows[inside] - lo] = self.dp[a:b][inside]
            dn[rows[inside] - lo] = self.dn[a:b][inside]
            if local is not None:  # the reader turns them by the node's A, normals by cof(A) / |det A|^(2/3)
                ai = local[:3, :3]
                dp = dp @ ai.T
                dn = dn @ _cofactor(ai).T / abs(np.linalg.det(ai)) ** (2.0 / 3.0)
            target = {"POSITION": _delta_accessor(packer, dp, minmax=True)}
            if (dn != 0).any():
                target["NORMAL"] = _delta_accessor(packer, dn, minmax=False)
            out.append(target)
        return out


def save_gltf(path, model, clips: Optional[Sequence[Clip]] = None, max_influences: Optional[int] = None) -> Path:
    """Write model (pyskin or pyskin.reference Model) and clips to path (.glb or .gltf + .bin).

    The whole scene: each part of model.parts a primitive of its mesh (consecutive parts "X",
    "X/1"... of one node one mesh), skinned meshes on a node of their own with their skin (each
    skin a run of the model's weight columns with their inverse bind matrices), meshes that
    follow a node on that joint's node (vertices, normals and morph deltas in its rest space),
    morph targets (mesh.weights the model's morph_weights, extras.targetNames) and the clips'
    weights channels. A model without parts is one skinned mesh.

    max_influences: keep the largest weights of each vertex and renormalise (glTF viewers often
    read only JOINTS_0 / WEIGHTS_0: max_influences=4); None writes every influence (ceil(k / 4)
    sets). A clip keeps its own tracks (STEP, LINEAR, CUBICSPLINE) where they can be written as they
    are, else is sampled at its key times and written LINEAR. Returns the path written.
    ValueError (before any file is opened) for what glTF cannot hold (see layout.scene_layout).
    """
    p = Path(os.fspath(path))
    suffix = p.suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise ValueError(f"save_gltf writes .glb or .gltf, not {p.suffix!r}")
    if not model.num_vertices:  # a BVH skeleton: pyskin's glTF files are skins, and a skin needs a mesh
        raise ValueError("save_gltf writes skinned meshes, and this model has no mesh (V = 0, a skeleton such as "
                         "a BVH file gives); write its motion with pyskin.save_bvh")
    rest_fn = getattr(model, "rest_local_transforms", None)
    rest = np.asarray(rest_fn() if callable(rest_fn) else model.rest_local, np.float64)
    parents = np.asarray(model.parents, np.int64)
    num = len(parents)
    columns = np.asarray(getattr(model, "columns", np.arange(num)), np.int64)
    layout = scene_layout(model, columns, model.weights_sparse())
    groups = layout.groups
    if groups[0].parts is None and np.array_equal(columns, np.arange(num)):
        ibm = getattr(model, "inverse_bind", None)
        ibm = np.asarray(ibm() if callable(ibm) else ibm if ibm is not None else model.bind_world_to_joint(),
                         np.float64)
    else:
        ibm = np.asarray(model.column_inverse_bind(), np.float64)
    names = _unique_names(list(getattr(model, "joint_names", None) or [f"joint{j}" for j in range(num)]))
    packer = _Packer()
    verts = np.asarray(model.bind_vertices, np.float32)
    # The file's own normals where the model came with them (hard edges, authored shading),
    # else the bind mesh's area-weighted ones.
    file_normals = getattr(model, "file_normals", None)
    normals = np.asarray(model.bind_normals if file_normals is None else file_normals, np.float32)
    faces = np.asarray(model.faces, np.int64)
    texcoords = getattr(model, "texcoords", None)
    j_all, w_all = _influence_sets(model, max_influences)
    vertex_group = np.zeros(len(verts), np.int64)
    for g, group in enumerate(groups):
        for lo, hi in group.vertex_ranges:
            vertex_group[lo:hi] = g
    blocks = _morph_blocks(model, groups, vertex_group)
    K = int(getattr(model, "num_morph_targets", 0))
    morph_weights = np.asarray(model.morph_weights, np.float32) if K else np.zeros(0, np.float32)
    # Nodes: the mesh nodes first, in the parts' order (the reader reads mesh nodes in node
    # order), then the other joints in joint order.
    node_of = [-1] * num
    mesh_nodes: List[int] = []
    plain: List[int] = []
    for g, group in enumerate(groups):
        mesh_nodes.append(g)
        if group.joint is None:
            plain.append(g)
        else:
            node_of[group.joint] = g
    following = len(groups)
    for k in range(num):
        if node_of[k] < 0:
            node_of[k] = following
            following += 1
    has_uv = texcoords is not None
    if groups[0].parts is not None:
        all_parts = [part for group in groups for part in group.parts or ()]
        file_looks, part_material = _part_materials(model, all_parts, has_uv)
        material_iter = iter(part_material)  # the parts' materials, in the order the groups list them
    arrays = _VertexArrays(verts, normals, texcoords, j_all, w_all, layout, model if K else None)
    meshes: List[Dict[str, Any]] = []
    prims_of_whole: List[Tuple[Dict[str, Any], Optional[int]]] = []
    for g, group in enumerate(groups):
        attrs_of: Dict[Tuple[int, int], Dict[str, int]] = {}
        targets_of: Dict[Tuple[int, int], List[Dict[str, int]]] = {}
        first, count = blocks[g]
        local = None if group.column is None else ibm[group.column]
        split: List[Tuple[np.ndarray, Tuple[int, int], Optional[int]]]
        if group.parts is None:  # a model without parts: one primitive per material (as always)
            face_materials = getattr(model, "face_materials", None)
            looks = getattr(model, "materials", None)
            if face_materials is not None and looks:
                ids = np.asarray(face_materials)
                split = [(faces[ids == k], (0, len(verts)), k) for k in range(len(looks))]
                split = [s for s in split if len(s[0])]
            else:
                split = [(faces, (0, len(verts)), 0)]
        else:
            split = [(faces[part.faces[0]: part.faces[1]], (int(part.vertices[0]), int(part.vertices[1])),
                      next(material_iter)) for part in group.parts]
        prims: List[Dict[str, Any]] = []
        for tris, (lo, hi), material_index in split:
            if (lo, hi) not in attrs_of:
                attrs_of[lo, hi] = arrays.attributes(packer, lo, hi, local, group.skin)
                targets_of[lo, hi] = arrays.targets(packer, lo, hi, local, first, count)
            prim: Dict[str, Any] = {"attributes": attrs_of[lo, hi], "mode": 4}
            itype, idtype = (USHORT, np.uint16) if hi - lo < 65535 else (UINT, np.uint32)
            if len(tris):
                prim["indices"] = packer.add((tris - lo).reshape(-1).astype(idtype), itype, "SCALAR",
                                             ELEMENT_ARRAY_BUFFER)
            else:
                prim["mode"] = 0  # no triangles: points, which readers skip
            if targets_of[lo, hi]:
                prim["targets"] = targets_of[lo, hi]
            if group.parts is not None and material_index is not None:
                prim["material"] = material_index
            prims.append(prim)
            prims_of_whole.append((prim, material_index))
        mesh: Dict[str, Any] = {"name": group.name, "primitives": prims}
        if count:
            mesh["weights"] = [float(x) for x in morph_weights[first: first + count]]
            prefix = f"{group.name}/"
            mesh["extras"] = {"targetNames": [n[len(prefix):] if n.startswith(prefix) else n
                                              for n in model.morph_names[first: first + count]]}
        meshes.append(mesh)
    if groups[0].parts is None:
        face_materials = getattr(model, "face_materials", None)
        looks = getattr(model, "materials", None)
        if face_materials is not None and looks:
            material = _materials(packer, looks, has_uv)
            for prim, look_index in prims_of_whole:
                prim["material"] = look_index
        else:
            material = _materials(packer, [{"base_color_factor": getattr(model, "base_color_factor", None),
                                            "base_color_texture": getattr(model, "base_color_texture", None),
                                            "base_color_sampler": getattr(model, "base_color_sampler", None)}],
                                  has_uv, skip_plain=True)
            if material is not None:
                prims_of_whole[0][0]["material"] = 0
    else:
        material = _materials(packer, file_looks, has_uv) if file_looks else None
    nodes: List[Dict[str, Any]] = [{} for _ in range(following)]
    for g in plain:
        group = groups[g]
        nodes[g] = {"name": group.name, "mesh": g, "skin": group.skin}
    for k in range(num):
        node: Dict[str, Any] = {"name": names[k], **_node_transform(rest[k])}
        children = [node_of[c] for c in range(num) if parents[c] == k]
        if children:
            node["children"] = children
        g = node_of[k]
        if g < len(groups):
            node["mesh"] = g
            if groups[g].skin is not None:
                node["skin"] = groups[g].skin
        nodes[node_of[k]] = node
    skins = []
    for cs in layout.skins:
        acc = packer.add(np.transpose(ibm[cs], (0, 2, 1)).astype(np.float32), FLOAT, "MAT4")
        skins.append({"joints": [node_of[int(columns[c])] for c in cs], "inverseBindMatrices": acc})
    doc: Dict[str, Any] = {
        "asset": {"version": "2.0", "generator": "pyskin"},
        "scene": 0,
        "scenes": [{"nodes": plain + [node_of[k] for k in range(num) if parents[k] < 0]}],
        "nodes": nodes,
        "meshes": meshes,
    }
    if skins:
        doc["skins"] = skins
    if material is not None:
        doc.update(material)
    animations = []
    for i, c in enumerate(clips or []):
        weights = functools.partial(_weights_channels, packer, c, blocks, mesh_nodes, morph_weights, index=i)
        animations.append(_clip_channels(packer, c, rest, node_of, i, weights=weights))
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
