"""Read a glTF 2.0 scene into the keyword arguments of Model.from_arrays, plus its clips,
parts, normals and base colour (trimesh's load_kwargs style: reading and building are apart).

What is read (the glTF 2.0 specification, not one exporter's habits; docs/conventions.md,
"glTF scenes and parts"):
- The default scene, every mesh node of it in node order (or, with skin=N, every node that
  uses skins[N]); each TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN primitive in order,
  concatenated without welding; other modes are skipped and reported.
- A skinned mesh weighs its skin's weight columns (each skin keeps its inverseBindMatrices, or
  identity); its node's own transform is ignored (the specification says so). A mesh without a
  skin follows its node: its vertices in the node's rest world space, weight 1 on its column.
- The skeleton: every skin's joints, in any order, reordered parents first (JOINTS_n
  remapped), and every node a mesh follows with its ancestors; several roots make a forest;
  an animated node above or between them is a joint too (no skin weighs it); other nodes
  above or between joints (an "Armature") fold into the joint's rest transform.
- JOINTS_n / WEIGHTS_n for every n; the same joint twice in a row is summed.
- Morph targets (sec. 3.7.2.2): POSITION and NORMAL deltas of every primitive (TANGENT is not
  read), K_mesh targets per mesh node read, concatenated in node order; default weights from
  node.weights, else mesh.weights, else zeros; names "mesh/target" (mesh.extras.targetNames).
- animations: translation / rotation / scale channels of joints become pyskin.Clip tracks,
  weights channels of mesh nodes its morph-weight tracks; channels of other nodes are skipped
  and reported.
"""
from __future__ import annotations

import io
import json
import os
import re
from pathlib import Path
from typing import Any, Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from .._checks import affine_array
from ..clip import Clip, KeyframeTrack, WeightsTrack, trs_matrix
from ..kinematics import world_transforms
from ..part import Part
from .accessors import read_accessor
from .container import Document, get_index, get_int, read_document

__all__ = ["FROM_ARRAYS_KEYS", "load_gltf_arrays"]

# The keys of load_gltf_arrays' dict that Model.from_arrays takes; the others are extras.
FROM_ARRAYS_KEYS = ("parents", "rest_local", "vertices", "faces", "weights", "inverse_bind", "columns",
                    "joint_names", "source_nodes", "name", "paths", "morph_targets", "morph_names", "morph_weights")
TRIANGLES, STRIP, FAN = 4, 5, 6
MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP"}


def _numbers(doc: Document, value: Any, n: int, where: str) -> List[float]:
    """value as a list of n numbers within the float32 range (no NaN, inf or 400-digit integer)."""
    if not isinstance(value, list) or len(value) != n or not all(type(x) in (int, float) for x in value):
        raise doc.error(where, f"must be an array of {n} numbers")  # type(): true is no number
    if not all(abs(x) <= 3.4e38 for x in value):
        raise doc.error(where, "holds a non-finite number")
    return value


def _floats(doc: Document, value: Any, n: int, where: str, default: Optional[List[float]] = None) -> np.ndarray:
    if value is None and default is not None:
        return np.array(default, np.float64)
    return np.array(_numbers(doc, value, n, where), np.float64)


_TRS_DEFAULTS = (("translation", [0.0, 0.0, 0.0]), ("rotation", [0.0, 0.0, 0.0, 1.0]), ("scale", [1.0, 1.0, 1.0]))


class _Nodes:
    """The node graph: parents (two parents and cycles refused), local transforms and TRS."""

    def __init__(self, doc: Document) -> None:
        self.doc = doc
        nodes = doc.array("nodes")
        n = len(nodes)
        self.count = n
        parent = [-1] * n
        self.names: List[str] = []
        # Each node's numbers are checked one by one in Python, then converted all at once (a
        # numpy call per node would cost more than the rest of the reading for 10^5 nodes).
        trs_nodes: List[int] = []
        trs_values: Tuple[List[List[float]], List[List[float]], List[List[float]]] = ([], [], [])
        matrix_nodes: List[int] = []
        matrices: List[List[float]] = []
        for i in range(n):
            node = doc.item("nodes", i, "nodes")
            place = f"nodes[{i}]"
            name = node.get("name")
            self.names.append(name if isinstance(name, str) and name else f"node{i}")
            children = node.get("children", [])
            if not isinstance(children, list):
                raise doc.error(f"{place}.children", "must be an array")
            for k, c in enumerate(children):
                c = get_index(doc, c, n, "nodes", f"{place}.children[{k}]")
                if c == i:
                    raise doc.error(f"{place}.children[{k}]", "a node cannot be its own child (cycle)")
                if parent[c] != -1:
                    raise doc.error(f"nodes[{c}]", f"has two parents (nodes {parent[c]} and {i})")
                parent[c] = i
            if "matrix" in node:
                matrix_nodes.append(i)
                matrices.append(_numbers(doc, node["matrix"], 16, f"{place}.matrix"))
            else:
                trs_nodes.append(i)
                for values, (key, default) in zip(trs_values, _TRS_DEFAULTS):
                    value = node.get(key)
                    values.append(default if value is None else _numbers(doc, value, len(default), f"{place}.{key}"))
        self.parent = np.array(parent, np.int64)
        self.local = np.zeros((n, 4, 4))
        # Each node's TRS (translation (n, 3), unit quaternion (n, 4), scale (n, 3)); a node given
        # by a matrix has has_trs False and the identity's TRS.
        self.has_trs = np.zeros(n, bool)
        self.t, self.r, self.s = np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), np.ones((n, 3))
        if matrix_nodes:
            m = np.array(matrices, np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major in glTF
            bad = np.abs(m[:, 3] - [0, 0, 0, 1]).max(axis=1) > 1e-6
            if bad.any():
                raise doc.error(f"nodes[{matrix_nodes[int(np.argmax(bad))]}].matrix",
                                "last row must be 0 0 0 1 (an affine transform)")
            self.local[matrix_nodes] = m
        if trs_nodes:
            t, r, sc = (np.array(values, np.float64).reshape(len(trs_nodes), -1) for values in trs_values)
            norm = np.linalg.norm(r, axis=1)
            bad = ~(norm > 1e-6)
            if bad.any():
                raise doc.error(f"nodes[{trs_nodes[int(np.argmax(bad))]}].rotation",
                                "is not a unit quaternion (its length is 0)")
            r = r / norm[:, None]
            self.local[trs_nodes] = trs_matrix(t, r, sc)
            self.has_trs[trs_nodes] = True
            self.t[trs_nodes], self.r[trs_nodes], self.s[trs_nodes] = t, r, sc
        # Cycles: walking up from any node must reach a root within n steps. Each node is
        # walked once (a walk stops at a node already placed), so this is O(n) for any tree.
        depth = [-1] * n
        root = [-1] * n
        for i in range(n):
            chain = []
            k = i
            while k != -1 and depth[k] < 0:
                chain.append(k)
                if len(chain) > n:
                    raise doc.error(f"nodes[{i}]", "is part of a cycle of children")
                k = parent[k]
            base, top = (-1, chain[-1]) if k == -1 else (depth[k], root[k])
            for step, node_index in enumerate(reversed(chain)):
                depth[node_index] = base + 1 + step
                root[node_index] = top
        self.depth = np.array(depth, np.int64)
        self.root = root  # each node's root (the top of its tree)
        self.order = sorted(range(n), key=depth.__getitem__)  # parents before their children

    def root_of(self, i: int) -> int:
        return self.root[i]


def _scene_roots(doc: Document, nodes: _Nodes) -> set:
    scenes = doc.array("scenes")
    if not scenes:
        return {i for i in range(nodes.count) if nodes.parent[i] == -1}
    index = doc.index("scenes", doc.json.get("scene", 0), "scene")
    scene = doc.item("scenes", index, "scene")
    roots = scene.get("nodes", [])
    if not isinstance(roots, list):
        raise doc.error(f"scenes[{index}].nodes", "must be an array")
    for k, r in enumerate(roots):
        r = get_index(doc, r, nodes.count, "nodes", f"scenes[{index}].nodes[{k}]")
        if nodes.parent[r] != -1:
            raise doc.error(f"scenes[{index}].nodes[{k}]", f"node {r} is not a root (it has a parent)")
    return set(roots)


def _skin_joints(doc: Document, nodes: _Nodes, skin_index: int, roots: set) -> List[int]:
    """skins[skin_index].joints, checked: node indices of the scene, each once."""
    skin = doc.item("skins", skin_index, "skins")
    place = f"skins[{skin_index}]"
    joints = skin.get("joints")
    if not isinstance(joints, list) or not joints:
        raise doc.error(f"{place}.joints", "must be a non-empty array of node indices")
    seen: set = set()
    out: List[int] = []
    for k, node in enumerate(joints):
        node = get_index(doc, node, nodes.count, "nodes", f"{place}.joints[{k}]")
        if node in seen:
            raise doc.error(f"{place}.joints[{k}]", f"node {node} is listed twice")
        if nodes.root_of(node) not in roots:
            raise doc.error(f"{place}.joints[{k}]", f"node {node} is not in the scene")
        seen.add(node)
        out.append(node)
    return out


def _skin_inverse_binds(doc: Document, skin_index: int, count: int) -> np.ndarray:
    """(count, 4, 4) float64: skins[skin_index]'s inverse bind matrices in its joints' order
    (identity without the accessor), finite and usable (affine, invertible, det > 0)."""
    skin = doc.item("skins", skin_index, "skins")
    place = f"skins[{skin_index}]"
    if "inverseBindMatrices" not in skin:
        return np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
    where = f"{place}.inverseBindMatrices"
    raw = read_accessor(doc, skin["inverseBindMatrices"], where, expect_types=("MAT4",))
    if raw.dtype.kind != "f" or len(raw) < count:
        raise doc.error(where, f"must be {count} float MAT4 (one per joint), has {len(raw)}")
    mats = np.transpose(raw[:count], (0, 2, 1)).astype(np.float64)  # column-major in glTF
    bad = ~np.isfinite(mats).all(axis=(1, 2)) | (np.abs(mats).max(axis=(1, 2)) > 3.4e38)
    if bad.any():
        raise doc.error(where, f"matrix {int(np.argmax(bad))} is not finite")
    return mats


def _animated_nodes(doc: Document, count: int) -> set:
    """The nodes that some animation channel moves (a translation, rotation or scale target).
    Only a first look: _clips checks every channel and raises at its place."""
    out: set = set()
    for anim in doc.array("animations"):
        channels = anim.get("channels") if isinstance(anim, dict) else None
        for ch in channels if isinstance(channels, list) else []:
            target = ch.get("target") if isinstance(ch, dict) else None
            if not isinstance(target, dict) or target.get("path") not in ("translation", "rotation", "scale"):
                continue
            node = target.get("node")
            if type(node) is int and 0 <= node < count:
                out.add(node)
    return out


def _skeleton(doc: Document, nodes: _Nodes, joint_lists: List[List[int]], carriers: List[int]):
    """The model's joints, parents first: every node of joint_lists (the skins' joints, placed
    skin by skin in each skin's order) and every node of carriers (nodes whose meshes follow
    them) with all its ancestors, and every animated node above or between them (its channels
    move all below it: a joint of the model that no skin weighs). Other nodes above or between
    them fold into the next joint's rest transform. Returns (placed: node -> model index,
    order (J,) nodes, parents, rest_local, prefix, rest TRS, names)."""
    keep = {nd for joints in joint_lists for nd in joints}
    parent = nodes.parent.tolist()
    walked: set = set()  # carriers and their ancestors (each walked once: linear time)
    for nd in carriers:
        while nd != -1 and nd not in walked:
            walked.add(nd)
            nd = parent[nd]
    keep |= walked
    animated = _animated_nodes(doc, nodes.count)
    if animated:
        above_kept: set = set()  # the strict ancestors of kept nodes (each walked once)
        for nd in list(keep):
            nd = parent[nd]
            while nd != -1 and nd not in above_kept:
                above_kept.add(nd)
                nd = parent[nd]
        keep |= above_kept & animated
    # Each kept node's nearest kept ancestor, and the other nodes folded on the way: for every
    # node, parents first, its nearest kept ancestor and the product of the locals between them
    # (one product per node, however many joints sit below a folded node).
    above: List[int] = [-1] * nodes.count
    fold: List[Optional[np.ndarray]] = [None] * nodes.count  # None: the identity
    for x in nodes.order:
        p = parent[x]
        if p == -1 or p in keep:
            above[x] = p
        else:
            above[x] = above[p]
            fold[x] = nodes.local[p] if fold[p] is None else fold[p] @ nodes.local[p]
    order: List[int] = []
    placed: Dict[int, int] = {}

    def place_joint(node: int) -> None:
        chain = []
        while node not in placed and node != -1:
            chain.append(node)
            node = above[node]
        for nd in reversed(chain):
            placed[nd] = len(order)
            order.append(nd)

    for joints in joint_lists:
        for node in joints:
            place_joint(node)
    for node in carriers:
        place_joint(node)
    num = len(order)
    parents = np.array([placed[above[nd]] if above[nd] != -1 else -1 for nd in order], np.int32)
    pre = np.broadcast_to(np.eye(4), (num, 4, 4)).copy()
    for j, nd in enumerate(order):
        folded = fold[nd]
        if folded is not None:
            pre[j] = folded
    rest = pre @ nodes.local[order]
    rest_trs = (nodes.t[order], nodes.r[order], nodes.s[order])
    names: List[str] = []
    seen: Dict[str, int] = {}
    taken = {nodes.names[nd] for nd in order}
    for nd in order:
        base = nodes.names[nd]
        if base in seen:
            n = seen[base]
            while f"{base}.{n}" in taken:
                n += 1
            seen[base] = n + 1
            names.append(f"{base}.{n}")
            taken.add(names[-1])
        else:
            seen[base] = 1
            names.append(base)
    # Model.from_arrays refuses singular and mirroring transforms; say so here, at the file's place.
    # One batched check of the set; the matrices one by one only to name the first bad one.
    if not _all_affine(rest):
        for j, nd in enumerate(order):
            _check_affine(doc, rest[j], f"nodes[{nd}]", "its rest transform (ancestors folded in)")
    return placed, np.array(order, np.int64), parents, rest, pre, rest_trs, names


def _check_inverse_binds(doc: Document, skin_index: int, mats: np.ndarray) -> None:
    if not _all_affine(mats):
        for k in range(len(mats)):
            _check_affine(doc, mats[k], f"skins[{skin_index}].inverseBindMatrices", f"matrix {k}")


def _all_affine(mats: np.ndarray) -> bool:
    try:
        affine_array(mats, (None, 4, 4), "m")
    except ValueError:
        return False
    return True


def _check_affine(doc: Document, m: np.ndarray, where: str, what: str) -> None:
    try:
        affine_array(m, (4, 4), "m")
    except ValueError as e:
        reason = str(e).split(", but ", 1)[-1]
        raise doc.error(where, f"{what} is not usable: {reason}") from None


def _triangles(mode: int, indices: np.ndarray) -> np.ndarray:
    n = len(indices)
    if mode == TRIANGLES:
        return indices[: n - n % 3].reshape(-1, 3)
    if n < 3:
        return np.zeros((0, 3), np.int64)
    i = np.arange(n - 2)
    if mode == STRIP:  # glTF: triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2})
        return np.stack([indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]], 1)
    return np.stack([indices[i + 1], indices[i + 2], np.full(n - 2, indices[0])], 1)  # FAN


_SET_NAME = re.compile(r"(?:JOINTS|WEIGHTS)_(0|[1-9][0-9]{0,5})")


def _influences(doc: Document, attrs: Dict[str, Any], count: int, num_joints: int, file_to_model: np.ndarray,
                where: str) -> Tuple[np.ndarray, np.ndarray]:
    """(count, 4n) model joint indices and weights from JOINTS_n / WEIGHTS_n."""
    # Set indices are decimal without leading zeros (spec 3.7.2.1): "JOINTS_00" is no set.
    sets = sorted(int(m.group(1)) for k in attrs if (m := _SET_NAME.fullmatch(k)) and m.group(0)[0] == "W")
    jsets = sorted(int(m.group(1)) for k in attrs if (m := _SET_NAME.fullmatch(k)) and m.group(0)[0] == "J")
    if not sets or sets != jsets:
        raise doc.error(where, "a skinned primitive needs matching JOINTS_n and WEIGHTS_n attributes")
    js, ws = [], []
    for n in sets:
        jplace, wplace = f"{where}.JOINTS_{n}", f"{where}.WEIGHTS_{n}"
        j = read_accessor(doc, attrs[f"JOINTS_{n}"], jplace, normalize=False, expect_types=("VEC4",))
        w = read_accessor(doc, attrs[f"WEIGHTS_{n}"], wplace, expect_types=("VEC4",))
        if j.dtype.kind == "f" or j.min(initial=0) < 0:
            raise doc.error(jplace, "must be unsigned byte or short joint indices")
        if w.dtype.kind != "f":
            raise doc.error(wplace, "must be float or normalized unsigned byte / short")
        if len(j) != count or len(w) != count:
            raise doc.error(where, f"JOINTS_{n}/WEIGHTS_{n} have {len(j)}/{len(w)} rows, POSITION has {count}")
        if not np.all(np.isfinite(w)):
            raise doc.error(wplace, f"vertex {int(np.argmax(~np.isfinite(w).all(1)))} has a non-finite weight")
        if (w < 0).any():
            raise doc.error(wplace, f"vertex {int(np.argmax((w < 0).any(1)))} has a negative weight")
        if j.max(initial=0) >= num_joints:
            v = int(np.argmax((j >= num_joints).any(1)))
            raise doc.error(jplace, f"vertex {v} uses joint {int(j[v].max())}; the skin has {num_joints} joints")
        js.append(file_to_model[j])
        ws.append(w)
    joints, weights = np.concatenate(js, 1), np.concatenate(ws, 1)
    zero = ~(weights > 0).any(1)
    if zero.any():
        raise doc.error(f"{where}.WEIGHTS_0", f"vertex {int(np.argmax(zero))} has only zero weights")
    return joints, weights


def _csr(joints: np.ndarray, weights: np.ndarray, num_joints: int):
    """Rows of (joint, weight) slots -> CSR with each joint once (repeats summed), ascending."""
    v, k = joints.shape
    keep = weights > 0
    rows = np.repeat(np.arange(v), k)[keep.ravel()]
    cols = joints.ravel()[keep.ravel()]
    vals = weights.ravel()[keep.ravel()]
    key = rows * num_joints + cols
    uniq, inverse = np.unique(key, return_inverse=True)
    summed = np.bincount(inverse, weights=vals, minlength=len(uniq))
    urow = uniq // num_joints
    offsets = np.zeros(v + 1, np.int64)
    np.add.at(offsets, urow + 1, 1)
    return np.cumsum(offsets), (uniq % num_joints).astype(np.int32), summed


_WRAPS = (10497, 33071, 33648)   # REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT
_FILTERS = (9728, 9729, 9984, 9985, 9986, 9987)   # NEAREST, LINEAR and the mipmap ones (minFilter)


def _sampler(doc: Document, texture: Dict[str, Any], texture_index: Any) -> Optional[Dict[str, int]]:
    """textures[i]'s sampler as {wrapS, wrapT, magFilter} (the keys it gives), None when it has
    none (glTF's defaults: REPEAT, and a filter the viewer picks: pyskin's is bilinear)."""
    if "sampler" not in texture:
        return None
    index = texture["sampler"]
    sampler = doc.item("samplers", index, f"textures[{texture_index}].sampler")
    place = f"samplers[{index}]"
    out: Dict[str, int] = {}
    for key, allowed in (("wrapS", _WRAPS), ("wrapT", _WRAPS), ("magFilter", _FILTERS[:2]), ("minFilter", _FILTERS)):
        if key not in sampler:
            continue
        value = get_int(doc, sampler, key, place)
        if value not in allowed:
            raise doc.error(f"{place}.{key}", f"{value} is not a glTF {key} ({', '.join(map(str, allowed))})")
        if key != "minFilter":  # no mipmaps here: a texel of a far surface is sampled as a near one
            out[key] = value
    return out


def _image(doc: Document, texture_index: Any, where: str, notes: List[str]) -> Optional[np.ndarray]:
    texture = doc.item("textures", texture_index, where)
    source = texture.get("source")
    if source is None:
        notes.append(f"{where}: texture has no PNG/JPEG source; no texture")
        return None
    image = doc.item("images", source, f"textures[{texture_index}].source")
    iplace = f"images[{source}]"
    if "uri" in image:
        data = doc.uri_bytes(image["uri"], f"{iplace}.uri", ("image/png", "image/jpeg"))
    elif "bufferView" in image:
        view = doc.item("bufferViews", image["bufferView"], f"{iplace}.bufferView")
        vplace = f"bufferViews[{image['bufferView']}]"
        buffer = doc.buffer(view.get("buffer"), f"{vplace}.buffer")
        off = get_int(doc, view, "byteOffset", vplace, default=0)
        length = get_int(doc, view, "byteLength", vplace, minimum=1)
        if off + length > len(buffer):
            raise doc.error(vplace, f"bytes {off}..{off + length} run past its buffer ({len(buffer)} bytes)")
        data = buffer[off: off + length]
    else:
        raise doc.error(iplace, "has neither uri nor bufferView")
    if not data.startswith((b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff")):
        raise doc.error(iplace, "is not a PNG or JPEG image")
    try:
        from PIL import Image
    except ImportError:
        notes.append(f"{iplace}: Pillow is not installed (pip install pillow); texture not decoded")
        return None
    try:
        with Image.open(io.BytesIO(data)) as im:
            size = (im.width, im.height)
            rgba = None if size[0] * size[1] > 1 << 26 else np.asarray(im.convert("RGBA"), np.uint8).copy()
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as e:
        raise doc.error(iplace, f"cannot decode the image: {str(e)[:80]}") from None
    if rgba is None:
        raise doc.error(iplace, f"image of {size[0]}x{size[1]} is too large")
    return rgba


def _material(doc: Document, index: Optional[int],
              notes: List[str]) -> Tuple[np.ndarray, Optional[np.ndarray], Optional[Dict[str, int]]]:
    """(base colour factor (4,), texture (H, W, 4) uint8 or None, its sampler or None)."""
    if index is None:
        return np.ones(4), None, None
    mat = doc.item("materials", index, "materials")
    pbr = mat.get("pbrMetallicRoughness", {})
    if not isinstance(pbr, dict):
        raise doc.error(f"materials[{index}].pbrMetallicRoughness", "must be an object")
    place = f"materials[{index}].pbrMetallicRoughness"
    factor = _floats(doc, pbr.get("baseColorFactor"), 4, f"{place}.baseColorFactor", [1, 1, 1, 1])
    if not ((factor >= 0.0) & (factor <= 1.0)).all():  # the specification's range: a colour, linear
        raise doc.error(f"{place}.baseColorFactor", f"must be 4 numbers in [0, 1], got {factor.tolist()}"[:120])
    tex = pbr.get("baseColorTexture")
    image, sampler = None, None
    if tex is not None:
        if not isinstance(tex, dict):
            raise doc.error(f"{place}.baseColorTexture", "must be an object")
        tex_coord = tex.get("texCoord", 0)  # a set index (TEXCOORD_n): a JSON integer, as every index
        if isinstance(tex_coord, bool) or not isinstance(tex_coord, int) or tex_coord < 0:
            shown = json.dumps(tex_coord)[:30]
            raise doc.error(f"{place}.baseColorTexture.texCoord", f"must be an integer set index >= 0, not {shown}")
        if tex_coord != 0:
            notes.append(f"materials[{index}]: baseColorTexture uses a texCoord other than 0; not read")
        else:
            image = _image(doc, tex.get("index"), f"materials[{index}].baseColorTexture.index", notes)
            if image is not None:
                sampler = _sampler(doc, doc.item("textures", tex.get("index"), "baseColorTexture.index"),
                                   tex.get("index"))
    return factor, image, sampler


def _vertex_attribute(doc: Document, attrs: Dict[str, Any], name: str, kind: str, count: int,
                      where: str) -> Optional[np.ndarray]:
    """The optional per-vertex attribute ``name`` (e.g. NORMAL, VEC3) of a primitive as the
    accessor holds it, None when absent; count finite rows or a ParseError at ``where.name``."""
    if name not in attrs:
        return None
    place = f"{where}.{name}"
    values = read_accessor(doc, attrs[name], place, expect_types=(kind,))
    if len(values) != count or not np.all(np.isfinite(values)):
        raise doc.error(place, f"must be {count} finite {kind}")
    return values


class _Binding(NamedTuple):
    """How a mesh node's vertices are weighted: by its skin (skin index, the skin's joint count
    and each file joint's weight column) or, for a mesh that follows its node, weight 1 on one
    column with the vertices moved to the node's rest world space."""

    skin: Optional[int]
    num_joints: int = 0
    to_column: Optional[np.ndarray] = None
    column: int = 0
    world: Optional[np.ndarray] = None


def _rigid_normals(world: np.ndarray, nrm: np.ndarray) -> np.ndarray:
    """Normals carried by an affine world transform: cof(A) n normalised (zero stays zero)."""
    a = world[:3, :3]
    cof = np.stack([np.cross(a[:, 1], a[:, 2]), np.cross(a[:, 2], a[:, 0]), np.cross(a[:, 0], a[:, 1])], axis=1)
    out = nrm.astype(np.float64) @ cof.T
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0)


class _Morphs:
    """The morph targets of the mesh nodes read: each node's first target and count, and each
    target's deltas per primitive read (first vertex, (count, 3) dpositions, dnormals)."""

    def __init__(self) -> None:
        self.node_targets: Dict[int, Tuple[int, int]] = {}  # mesh node -> (first target, K_mesh)
        self.names: List[str] = []
        self.defaults: List[float] = []
        self.deltas: List[List[Tuple[int, np.ndarray, np.ndarray]]] = []

    def add_node(self, doc: Document, i: int, mesh_index: int, mesh: Dict[str, Any], mesh_name: str,
                 prims: List[Any]) -> int:
        """Register node i's targets (checked: the same count in every primitive, weights of that
        length); returns K_mesh."""
        count = None
        for p, prim in enumerate(prims):
            targets = prim.get("targets", []) if isinstance(prim, dict) else []
            where = f"meshes[{mesh_index}].primitives[{p}].targets"
            if not isinstance(targets, list) or not all(isinstance(t, dict) for t in targets):
                raise doc.error(where, "must be an array of objects")
            if count is None:
                count = len(targets)
            elif len(targets) != count:
                raise doc.error(where, f"has {len(targets)} targets, primitives[0] has {count} "
                                       "(every primitive of a mesh has the same targets)")
        k_mesh = count or 0
        node = doc.json["nodes"][i]
        if "weights" in node:
            defaults = self._weights(doc, node["weights"], k_mesh, f"nodes[{i}].weights")
        elif "weights" in mesh:
            defaults = self._weights(doc, mesh["weights"], k_mesh, f"meshes[{mesh_index}].weights")
        else:
            defaults = [0.0] * k_mesh
        if not k_mesh:
            return 0
        extras = mesh.get("extras")
        given = extras.get("targetNames") if isinstance(extras, dict) else None
        if not (isinstance(given, list) and len(given) == k_mesh and all(isinstance(n, str) for n in given)):
            given = [str(k) for k in range(k_mesh)]
        self.node_targets[i] = (len(self.names), k_mesh)
        self.names.extend(f"{mesh_name}/{n}" for n in given)
        self.defaults.extend(defaults)
        self.deltas.extend([] for _ in range(k_mesh))
        return k_mesh

    @staticmethod
    def _weights(doc: Document, value: Any, k_mesh: int, where: str) -> List[float]:
        if not isinstance(value, list) or len(value) != k_mesh:
            n = len(value) if isinstance(value, list) else "no array of"
            raise doc.error(where, f"has {n} weights for {k_mesh} morph targets (one per target)")
        return [float(x) for x in _numbers(doc, value, k_mesh, where)]

    def read_primitive(self, doc: Document, i: int, prim: Dict[str, Any], where: str, base: int, count: int,
                       world: Optional[np.ndarray]) -> None:
        """The deltas of node i's primitive ``prim`` (vertices base .. base + count), moved by the
        3x3 of ``world`` for a mesh that follows its node (normals by its cofactor over
        |det|^(2/3): a rotation times a uniform scale turns them as it turns the normals)."""
        if i not in self.node_targets:
            return
        first = self.node_targets[i][0]
        for t, target in enumerate(prim.get("targets", [])):
            tplace = f"{where}.targets[{t}]"
            dp = _target_attribute(doc, target, "POSITION", count, tplace)
            dn = _target_attribute(doc, target, "NORMAL", count, tplace)
            if world is not None:
                a = world[:3, :3]
                dp = dp @ a.T
                cof = np.stack([np.cross(a[:, 1], a[:, 2]), np.cross(a[:, 2], a[:, 0]), np.cross(a[:, 0], a[:, 1])],
                               axis=1)
                dn = dn @ cof.T / abs(np.linalg.det(a)) ** (2.0 / 3.0)
            self.deltas[first + t].append((base, dp, dn))

    def arrays(self, num_vertices: int):
        """(sparse targets or None, names, default weights (K,) float64)."""
        K = len(self.names)
        if not K:
            return None, [], np.zeros(0)
        offsets = [0]
        verts, dps, dns = [], [], []
        for runs in self.deltas:
            n = 0
            for base, dp, dn in runs:
                dp32, dn32 = dp.astype(np.float32), dn.astype(np.float32)
                keep = np.flatnonzero((dp32 != 0).any(axis=1) | (dn32 != 0).any(axis=1))
                verts.append(base + keep)
                dps.append(dp32[keep])
                dns.append(dn32[keep])
                n += len(keep)
            offsets.append(offsets[-1] + n)
        if not verts:
            verts, dps, dns = [np.zeros(0, np.int64)], [np.zeros((0, 3), np.float32)], [np.zeros((0, 3), np.float32)]
        sparse = (np.array(offsets, np.uint32), np.concatenate(verts).astype(np.int32), np.concatenate(dps),
                  np.concatenate(dns))
        return sparse, list(self.names), np.array(self.defaults, np.float64)


def _target_attribute(doc: Document, target: Dict[str, Any], name: str, count: int, where: str) -> np.ndarray:
    """A morph target's (count, 3) float64 deltas of ``name`` (zeros without the attribute)."""
    if name not in target:
        return np.zeros((count, 3))
    place = f"{where}.{name}"
    values = read_accessor(doc, target[name], place, expect_types=("VEC3",))
    if values.dtype.kind != "f":
        raise doc.error(place, "must be float or normalized integers")
    if len(values) != count:
        raise doc.error(place, f"has {len(values)} deltas, the primitive has {count} vertices")
    if not (np.abs(values) <= 3.4e38).all():
        raise doc.error(place, f"delta {int(np.argmax(~(np.abs(values) <= 3.4e38).all(1)))} is not finite")
    return values.astype(np.float64)


def _mesh_parts(doc: Document, users: List[Tuple[int, _Binding]], joint_of: Dict[int, int], notes: List[str],
                where_none: str, morphs: _Morphs):
    """The mesh of each (node, binding) in order, each primitive in order: arrays concatenated
    without welding, and one Part per primitive read; the morph targets go to ``morphs``."""
    positions, normals, texcoords, faces, joints, weights = [], [], [], [], [], []
    materials: List[Optional[int]] = []  # the material index (None: none) of each primitive read
    face_counts: List[int] = []  # triangles per primitive read
    parts: List[Part] = []
    vertex_base: Dict[str, Tuple[int, int]] = {}  # a primitive's attributes (as JSON) -> (first vertex, count)
    has_normals, has_uv = True, True
    base = 0
    face_base = 0
    width = 0
    for i, binding in users:
        mesh_index = doc.json["nodes"][i]["mesh"]
        mesh = doc.item("meshes", mesh_index, f"nodes[{i}].mesh")
        prims = mesh.get("primitives")
        if not isinstance(prims, list) or not prims:
            raise doc.error(f"meshes[{mesh_index}].primitives", "must be a non-empty array")
        mesh_name = mesh.get("name")
        mesh_name = mesh_name if isinstance(mesh_name, str) and mesh_name else f"mesh{mesh_index}"
        morphs.add_node(doc, i, mesh_index, mesh, mesh_name, prims)
        vertex_base.clear()  # another mesh node is another copy of its vertices, even of the same mesh
        for p, prim in enumerate(prims):
            where = f"meshes[{mesh_index}].primitives[{p}]"
            if not isinstance(prim, dict):
                raise doc.error(where, "must be an object")
            mode = get_int(doc, prim, "mode", where, default=TRIANGLES, maximum=6)
            if mode in MODE_NAMES:
                notes.append(f"{where}: mode {MODE_NAMES[mode]} skipped (only triangles are skinned)")
                continue
            attrs = prim.get("attributes")
            if not isinstance(attrs, dict) or "POSITION" not in attrs:
                raise doc.error(f"{where}.attributes", "lacks POSITION")
            material = doc.index("materials", prim["material"], f"{where}.material") if "material" in prim else None
            # A mesh's primitives that name the same vertex accessors share their vertices (an
            # exporter splitting a mesh by material does this): read them once, so vertex i
            # stays the file's vertex i.
            shared = json.dumps(attrs, sort_keys=True, default=str)
            if shared in vertex_base:
                first, count = vertex_base[shared]
            else:
                pos = read_accessor(doc, attrs["POSITION"], f"{where}.POSITION", expect_types=("VEC3",))
                pos = pos.astype(np.float64)
                count = len(pos)
                if not np.all(np.isfinite(pos)) or np.abs(pos).max(initial=0) > 3.4e38:
                    v = int(np.argmax(~(np.isfinite(pos).all(1) & (np.abs(pos) <= 3.4e38).all(1))))
                    raise doc.error(f"{where}.POSITION", f"vertex {v} is not finite")
            if "indices" in prim:
                idx = read_accessor(doc, prim["indices"], f"{where}.indices", normalize=False,
                                    expect_types=("SCALAR",))
                if idx.dtype.kind == "f" or idx.min(initial=0) < 0:
                    raise doc.error(f"{where}.indices", "must be unsigned integers")
                idx = idx.reshape(-1)
                if idx.size and int(idx.max()) >= count:
                    raise doc.error(f"{where}.indices", f"index {int(idx.max())} is >= the vertex count {count}")
            else:
                idx = np.arange(count, dtype=np.int64)
            tris = _triangles(mode, idx)
            name = mesh_name if p == 0 else f"{mesh_name}/{p}"
            if shared in vertex_base:
                faces.append(tris + first)
                materials.append(material)
                face_counts.append(len(tris))
                parts.append(Part(name, joint_of.get(i), binding.skin, (first, first + count),
                                  (face_base, face_base + len(tris)), material))
                face_base += len(tris)
                continue
            vertex_base[shared] = (base, count)
            morphs.read_primitive(doc, i, prim, where, base, count, binding.world)
            nrm = _vertex_attribute(doc, attrs, "NORMAL", "VEC3", count, where)
            if binding.to_column is not None:
                j, w = _influences(doc, attrs, count, binding.num_joints, binding.to_column, f"{where}.attributes")
            else:  # follows its node: weight 1 on the node's column, at the node's rest place
                assert binding.world is not None
                j, w = np.full((count, 1), binding.column, np.int64), np.ones((count, 1))
                world = binding.world
                pos = pos @ world[:3, :3].T + world[:3, 3]
                if nrm is not None:
                    nrm = _rigid_normals(world, nrm)
            width = max(width, j.shape[1])
            uv = _vertex_attribute(doc, attrs, "TEXCOORD_0", "VEC2", count, where)
            if uv is not None:
                uv = uv.astype(np.float64)  # integer texcoords: KHR_mesh_quantization
            has_normals = has_normals and nrm is not None
            has_uv = has_uv and uv is not None
            normals.append(np.zeros((count, 3)) if nrm is None else nrm)
            texcoords.append(np.zeros((count, 2)) if uv is None else uv)
            positions.append(pos)
            faces.append(tris + base)
            joints.append(j)
            weights.append(w)
            materials.append(material)
            face_counts.append(len(tris))
            parts.append(Part(name, joint_of.get(i), binding.skin, (base, base + count),
                              (face_base, face_base + len(tris)), material))
            face_base += len(tris)
            base += count
    if not positions:
        raise doc.error(where_none, "its meshes have no triangle primitives")
    pad = [np.pad(a, ((0, 0), (0, width - a.shape[1]))) for a in joints]
    wpad = [np.pad(a, ((0, 0), (0, width - a.shape[1]))) for a in weights]
    return (np.concatenate(positions), np.concatenate(faces), np.concatenate(pad), np.concatenate(wpad),
            np.concatenate(normals) if has_normals else None, np.concatenate(texcoords) if has_uv else None,
            materials, face_counts, parts)


def _key_times(doc: Document, index: Any, where: str, cache: Dict[int, np.ndarray]) -> np.ndarray:
    """A sampler's input accessor as (K,) float64 key times, checked finite and increasing; read
    once per accessor."""
    key = doc.index("accessors", index, where)
    if key in cache:
        return cache[key]
    times = read_accessor(doc, key, where, expect_types=("SCALAR",))
    if times.dtype.kind != "f":
        raise doc.error(where, "key times must be floats")
    times = times.reshape(-1)
    # Array methods, not np.all/np.diff: their wrappers cost more than the check on short inputs.
    if not np.isfinite(times).all() or (len(times) > 1 and (times[1:] < times[:-1]).any()):
        raise doc.error(where, "key times must be finite and increasing")
    cache[key] = times
    return times


def _clips(doc: Document, nodes: _Nodes, order: np.ndarray, rest: np.ndarray, prefix: np.ndarray, rest_trs,
           morphs: _Morphs, morph_defaults: np.ndarray, notes: List[str]) -> List[Clip]:
    joint_of = {int(nd): j for j, nd in enumerate(order)}
    key_times: Dict[int, np.ndarray] = {}  # exporters share one input accessor among a clip's samplers
    clips = []
    for a, anim in enumerate(doc.array("animations")):
        place = f"animations[{a}]"
        if not isinstance(anim, dict):
            raise doc.error(place, "must be an object")
        name = anim.get("name")
        name = name if isinstance(name, str) and name else f"animation{a}"
        samplers = anim.get("samplers", [])
        channels = anim.get("channels", [])
        if not isinstance(samplers, list) or not isinstance(channels, list):
            raise doc.error(place, "samplers and channels must be arrays")
        tracks = []
        weight_tracks = []
        animated: Dict[Tuple[int, str], int] = {}  # (node, path) -> the channel that animates it
        for c, ch in enumerate(channels):
            cplace = f"{place}.channels[{c}]"
            if not isinstance(ch, dict) or not isinstance(ch.get("target"), dict):
                raise doc.error(cplace, "needs a target object")
            target = ch["target"]
            path = target.get("path")
            if path not in ("translation", "rotation", "scale", "weights"):
                notes.append(f"{cplace}: path {str(path)[:30]!r} ignored")
                continue
            if "node" not in target:
                continue
            node = get_index(doc, target["node"], nodes.count, "nodes", f"{cplace}.target.node")
            if path == "weights":
                if "mesh" not in doc.json["nodes"][node]:
                    raise doc.error(f"{cplace}.target.node", f"a weights channel needs a node with a mesh; node "
                                                             f"{node} has none")
                if node not in morphs.node_targets:
                    if not _has_targets(doc, node):
                        raise doc.error(f"{cplace}.target.node", f"a weights channel needs morph targets; the mesh "
                                                                 f"of node {node} has none")
                    notes.append(f"{cplace}: node {node}'s mesh is not read; its weights ignored")
                    continue
            elif node not in joint_of:
                notes.append(f"{cplace}: node {node} is not a joint of the skin; ignored")
                continue
            if (node, path) in animated:  # the specification: each target at most once per animation
                raise doc.error(f"{cplace}.target", f"animates the {path} of node {node} again "
                                                    f"(channels[{animated[node, path]}] does already)")
            animated[node, path] = c
            s = get_index(doc, ch.get("sampler"), len(samplers), f"{place}.samplers", f"{cplace}.sampler")
            if not isinstance(samplers[s], dict):
                raise doc.error(f"{cplace}.sampler", f"sampler {s} does not exist")
            sampler = samplers[s]
            splace = f"{place}.samplers[{s}]"
            interp = sampler.get("interpolation", "LINEAR")
            if interp not in ("STEP", "LINEAR", "CUBICSPLINE"):
                raise doc.error(f"{splace}.interpolation", f"unknown interpolation {str(interp)[:20]!r}")
            times = _key_times(doc, sampler.get("input"), f"{splace}.input", key_times)
            if path == "weights":
                weight_tracks.append(_weights_track(doc, sampler, splace, times, interp, morphs.node_targets[node]))
                continue
            width = 4 if path == "rotation" else 3
            values = read_accessor(doc, sampler.get("output"), f"{splace}.output",
                                   expect_types=("VEC4",) if width == 4 else ("VEC3",))
            if values.dtype.kind != "f":
                raise doc.error(f"{splace}.output", "must be float or normalized integers")
            per_key = 3 if interp == "CUBICSPLINE" else 1
            if len(values) != per_key * len(times):
                raise doc.error(f"{splace}.output", f"has {len(values)} values for {len(times)} key times "
                                                    f"({per_key} per key for {interp})")
            if not np.all(np.isfinite(values)):
                raise doc.error(f"{splace}.output", "holds a non-finite value")
            if per_key == 3:
                values = values.reshape(len(times), 3, width)
            if path == "rotation":
                keys = values[:, 1] if per_key == 3 else values
                if not (np.linalg.norm(keys, axis=-1) > 1e-6).all():
                    raise doc.error(f"{splace}.output", "holds a zero rotation quaternion")
            j = joint_of[node]
            if not nodes.has_trs[node]:
                notes.append(f"{cplace}: node {node} has a matrix; its channels apply to identity TRS")
            tracks.append(KeyframeTrack(j, path, times, values, interp))
        if tracks or weight_tracks:
            clips.append(Clip.from_tracks(name, rest, tracks, rest_trs, prefix, weight_tracks=weight_tracks,
                                          morph_defaults=morph_defaults))
        else:
            notes.append(f"{place}: no channel moves a joint of the skin; no clip")
    return clips


def _has_targets(doc: Document, node: int) -> bool:
    mesh = doc.item("meshes", doc.json["nodes"][node]["mesh"], f"nodes[{node}].mesh")
    prims = mesh.get("primitives")
    return isinstance(prims, list) and any(isinstance(p, dict) and p.get("targets") for p in prims)


def _weights_track(doc: Document, sampler: Dict[str, Any], splace: str, times: np.ndarray, interp: str,
                   targets: Tuple[int, int]) -> WeightsTrack:
    """A weights sampler's output (K_mesh scalars per key; in-tangent, value, out-tangent per key
    for CUBICSPLINE) as a WeightsTrack of the model's targets first .. first + K_mesh."""
    first, k_mesh = targets
    values = read_accessor(doc, sampler.get("output"), f"{splace}.output", expect_types=("SCALAR",))
    if values.dtype.kind != "f":
        raise doc.error(f"{splace}.output", "must be float or normalized integers")
    per_key = 3 if interp == "CUBICSPLINE" else 1
    values = values.reshape(-1)
    if len(values) != per_key * len(times) * k_mesh:
        raise doc.error(f"{splace}.output", f"has {len(values)} values for {len(times)} key times of "
                                            f"{k_mesh} morph targets ({per_key * k_mesh} per key for {interp})")
    if not np.isfinite(values).all() or not (np.abs(values) <= 3.4e38).all():
        raise doc.error(f"{splace}.output", "holds a non-finite value")
    shape = (len(times), 3, k_mesh) if per_key == 3 else (len(times), k_mesh)
    return WeightsTrack(first, times, values.reshape(shape), interp)


def load_gltf_arrays(path, skin: Optional[int] = None) -> Dict[str, Any]:
    """Read the default scene of a .gltf / .glb file (every mesh, as parts), or with ``skin=N``
    only the meshes of skins[N] (any node that uses it, as before scenes were read whole).

    Returns a dict with Model.from_arrays' keyword arguments (FROM_ARRAYS_KEYS):
        parents (J,) int32 (-1 for each root, parents first), rest_local (J, 4, 4) float64
        affine, vertices (V, 3) float32, faces (F, 3) int32, weights CSR (offsets (V+1,),
        joints (nnz,) weight columns int32, weights (nnz,) float64) as the file has them,
        inverse_bind (J, 4, 4) float64, or (C, 4, 4) with columns, columns (C,) int32 (the
        joint of each weight column) or None for one per joint, joint_names [str] (unique),
        source_nodes (J,) int64 (glTF node of each joint), name (the file's stem), paths
        {"gltf": Path}
    and extras: clips [pyskin.Clip], parts [pyskin.Part] (one per primitive read, in order),
    normals (V, 3) float32 or None, texcoords (V, 2) float32
    or None, base_color_factor (4,) float64, base_color_texture (H, W, 4) uint8 or None and
    base_color_sampler ({wrapS, wrapT, magFilter}, the keys the file gives, or None) (the
    first material's), notes [str] (what was skipped or ignored, and why), and for primitives
    of several materials: materials [{name, base_color_factor, base_color_texture}] (in order
    of first use; each with its base_color_sampler) and face_materials (F,) int32 (both None
    for one material).
    Raises pyskin.ParseError naming the file and the JSON place (``.line``, e.g. "accessors[3]").
    """
    p = Path(os.fspath(path))
    doc = read_document(p)
    # A file's NaNs and huge values are refused by explicit checks (a ParseError naming the
    # place); numpy's warnings on the way (a NaN cast to float64, an overflow) would only repeat it.
    with np.errstate(all="ignore"):
        return _read_scene(p, doc) if skin is None else _read(p, doc, skin)


def _read(p: Path, doc: Document, skin: int) -> Dict[str, Any]:
    """skins[skin]'s meshes only: every node that uses it, in node order."""
    skins = doc.array("skins")
    if not skins:
        raise doc.error("skins", "the file has no skin (pyskin reads skinned meshes)")
    if isinstance(skin, bool) or not isinstance(skin, int) or not 0 <= skin < len(skins):
        raise doc.error("skins", f"skin {skin!r} does not exist (the file has {len(skins)})")
    notes: List[str] = []
    nodes = _Nodes(doc)
    joints = _skin_joints(doc, nodes, skin, _scene_roots(doc, nodes))
    placed, order, parents, rest, prefix, rest_trs, names = _skeleton(doc, nodes, [joints], [])
    mats = _skin_inverse_binds(doc, skin, len(joints))
    file_to_model = np.array([placed[nd] for nd in joints], np.int64)
    # The skin's joints bind as the skin says; the other joints (animated nodes above or between
    # them) as they stand at rest: no vertex weighs them, but their bind pose is their place.
    ibm = np.linalg.inv(world_transforms(parents, rest))
    ibm[file_to_model] = mats
    _check_inverse_binds(doc, skin, mats)
    users = []
    for i in range(nodes.count):
        node = doc.json["nodes"][i]
        if "mesh" not in node:
            continue
        if "skin" not in node:
            notes.append(f"nodes[{i}]: mesh without a skin skipped")
            continue
        other = doc.index("skins", node["skin"], f"nodes[{i}].skin")
        if other != skin:
            notes.append(f"nodes[{i}]: mesh of skins[{other}] skipped (reading skins[{skin}])")
            continue
        users.append((i, _Binding(skin, len(order), file_to_model)))
    if not users:
        raise doc.error(f"skins[{skin}]", "no node uses this skin with a mesh")
    morphs = _Morphs()
    mesh = _mesh_parts(doc, users, placed, notes, f"skins[{skin}]", morphs)
    return _result(p, doc, nodes, order, parents, rest, prefix, rest_trs, names, ibm, None, mesh, morphs, notes)


def _read_scene(p: Path, doc: Document) -> Dict[str, Any]:
    """Every mesh of the default scene, in node order: skinned meshes of any skin (each skin's
    joints with its own inverse binds, as weight columns), and meshes that follow their node
    (on a joint, under one, or anywhere: weight 1 on that node's column)."""
    notes: List[str] = []
    nodes = _Nodes(doc)
    roots = _scene_roots(doc, nodes)
    skins = doc.array("skins")
    mesh_nodes: List[Tuple[int, Optional[int]]] = []
    for i in range(nodes.count):
        node = doc.json["nodes"][i]
        if "mesh" not in node:
            continue
        if nodes.root_of(i) not in roots:
            notes.append(f"nodes[{i}]: mesh not in the default scene; skipped")
            continue
        k = None
        if "skin" in node:
            if not skins:
                raise doc.error("skins", f"the file has no skin, but nodes[{i}] names one")
            k = doc.index("skins", node["skin"], f"nodes[{i}].skin")
        mesh_nodes.append((i, k))
    if not mesh_nodes:
        raise doc.error("nodes", "no node of the default scene has a mesh")
    used = sorted({k for _, k in mesh_nodes if k is not None})
    for k in range(len(skins)):
        if k not in used:
            notes.append(f"skins[{k}]: no mesh of the default scene uses it; its joints are not read")
    joint_lists = [_skin_joints(doc, nodes, k, roots) for k in used]
    carriers = [i for i, k in mesh_nodes if k is None]
    placed, order, parents, rest, prefix, rest_trs, names = _skeleton(doc, nodes, joint_lists, carriers)
    # Weight columns: each used skin's joints (ascending model index) with its own inverse
    # binds, then one column per node that meshes follow (the inverse of its rest world).
    column_joints: List[int] = []
    column_ibm: List[np.ndarray] = []
    bindings: Dict[int, _Binding] = {}
    for k, joints in zip(used, joint_lists):
        mats = _skin_inverse_binds(doc, k, len(joints))
        _check_inverse_binds(doc, k, mats)
        model_index = np.array([placed[nd] for nd in joints], np.int64)
        slots = np.argsort(model_index, kind="stable")
        to_column = np.empty(len(joints), np.int64)
        to_column[slots] = len(column_joints) + np.arange(len(joints))
        column_joints.extend(model_index[slots].tolist())
        column_ibm.append(mats[slots])
        bindings[k] = _Binding(k, len(joints), to_column)
    rest_world = world_transforms(parents, rest)
    node_column: Dict[int, int] = {}
    for i in carriers:
        j = placed[i]
        if j not in node_column:
            node_column[j] = len(column_joints)
            column_joints.append(j)
            column_ibm.append(np.linalg.inv(rest_world[j])[None])
    users = [(i, bindings[k] if k is not None else
              _Binding(None, column=node_column[placed[i]], world=rest_world[placed[i]])) for i, k in mesh_nodes]
    morphs = _Morphs()
    mesh = _mesh_parts(doc, users, placed, notes, "nodes", morphs)
    ibm = np.concatenate(column_ibm)
    columns: Optional[np.ndarray] = np.array(column_joints, np.int32)
    if len(column_joints) == len(order) and column_joints == list(range(len(order))):
        columns = None  # one column per joint: a one-skin file reads as it always did
    return _result(p, doc, nodes, order, parents, rest, prefix, rest_trs, names, ibm, columns, mesh, morphs, notes)


def _result(p: Path, doc: Document, nodes: _Nodes, order, parents, rest, prefix, rest_trs, names, ibm, columns,
            mesh, morphs: _Morphs, notes: List[str]) -> Dict[str, Any]:
    pos, faces, joints, weights, normals, uv, materials, face_counts, parts = mesh
    morph_targets, morph_names, morph_weights = morphs.arrays(len(pos))
    csr = _csr(joints, weights, len(ibm))
    # Each distinct material of the primitives read, in order of first use; faces say which.
    used: Dict[Optional[int], int] = {}
    looks: List[Dict[str, Any]] = []
    ids: List[int] = []   # each primitive's look
    for index in materials:
        if index not in used:
            used[index] = len(looks)
            factor, image, sampler = _material(doc, index, notes)
            name = doc.json["materials"][index].get("name") if index is not None else None
            looks.append({"name": name if isinstance(name, str) else f"material{len(looks)}",
                          "base_color_factor": factor, "base_color_texture": image, "base_color_sampler": sampler})
        ids.append(used[index])
    face_materials = np.repeat(np.array(ids, np.int32), face_counts) if len(looks) > 1 else None
    first: Dict[str, Any] = looks[0]
    clips = _clips(doc, nodes, order, rest, prefix, rest_trs, morphs, morph_weights, notes)
    return {
        "parents": parents, "rest_local": rest, "vertices": pos.astype(np.float32),
        "faces": faces.astype(np.int32), "weights": csr, "inverse_bind": ibm, "columns": columns,
        "joint_names": names, "source_nodes": order, "name": p.stem, "paths": {"gltf": p},
        "morph_targets": morph_targets, "morph_names": morph_names or None,
        "morph_weights": morph_weights if len(morph_weights) else None,
        "clips": clips, "parts": parts, "normals": None if normals is None else normals.astype(np.float32),
        "texcoords": None if uv is None else uv.astype(np.float32),
        "base_color_factor": first["base_color_factor"], "base_color_texture": first["base_color_texture"],
        "base_color_sampler": first["base_color_sampler"], "notes": notes,
        "materials": looks if face_materials is not None else None, "face_materials": face_materials,
    }
