"""Small glTF 2.0 files made in the tests: a builder that packs numpy arrays into one buffer
and writes .gltf (data: URI or a .bin beside it) or .glb. Not a test module."""
from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

CTYPES = {np.dtype("int8"): 5120, np.dtype("uint8"): 5121, np.dtype("int16"): 5122,
          np.dtype("uint16"): 5123, np.dtype("uint32"): 5125, np.dtype("float32"): 5126}
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class Builder:
    def __init__(self) -> None:
        self.data = bytearray()
        self.json: Dict[str, Any] = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": [],
                                     "nodes": [], "meshes": [], "skins": [], "scenes": [{"nodes": []}], "scene": 0}

    def view(self, raw: bytes, stride: Optional[int] = None) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        v: Dict[str, Any] = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if stride:
            v["byteStride"] = stride
        self.data += raw
        self.json["bufferViews"].append(v)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, values, dtype="float32", kind: Optional[str] = None, normalized: bool = False,
                 stride: Optional[int] = None, **extra) -> int:
        """values (count, n) -> an accessor; MAT4 values are (count, 4, 4) row-major (stored column-major)."""
        arr = np.asarray(values)
        if arr.ndim == 3:  # matrices: glTF stores columns
            arr = np.transpose(arr, (0, 2, 1)).reshape(len(arr), 16)
        if arr.ndim == 1:
            arr = arr[:, None]
        arr = np.ascontiguousarray(arr, dtype=dtype)
        count, n = arr.shape
        if stride:
            elem = arr.itemsize * n
            raw = bytearray(stride * count)
            for i in range(count):
                raw[i * stride: i * stride + elem] = arr[i].tobytes()
            view = self.view(bytes(raw), stride)
        else:
            view = self.view(arr.tobytes())
        acc = {"bufferView": view, "componentType": CTYPES[arr.dtype], "count": count,
               "type": kind or TYPES[n], **extra}
        if normalized:
            acc["normalized"] = True
        self.json["accessors"].append(acc)
        return len(self.json["accessors"]) - 1

    def node(self, **fields) -> int:
        self.json["nodes"].append(fields)
        return len(self.json["nodes"]) - 1

    def add(self, key: str, obj: Dict[str, Any]) -> int:
        self.json.setdefault(key, []).append(obj)
        return len(self.json[key]) - 1

    def finish(self) -> Dict[str, Any]:
        doc = json.loads(json.dumps(self.json))
        doc["buffers"] = [{"byteLength": len(self.data)}]
        return doc

    def write(self, path: Path, how: str = "auto", media: str = "application/octet-stream") -> Path:
        """how: 'data' (data: URI), 'bin' (a .bin beside it), 'glb'; auto picks by suffix."""
        path = Path(path)
        doc = self.finish()
        if how == "auto":
            how = "glb" if path.suffix == ".glb" else "data"
        if how == "glb":
            path.write_bytes(glb_bytes(doc, bytes(self.data)))
            return path
        if how == "data":
            doc["buffers"][0]["uri"] = f"data:{media};base64," + base64.b64encode(bytes(self.data)).decode()
        else:
            (path.parent / (path.stem + ".bin")).write_bytes(bytes(self.data))
            doc["buffers"][0]["uri"] = path.stem + ".bin"
        path.write_text(json.dumps(doc))
        return path


def glb_bytes(doc: Dict[str, Any], bin_data: Optional[bytes]) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    if bin_data is not None:
        b = bin_data + b"\0" * (-len(bin_data) % 4)
        chunks += struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def quat(axis, angle) -> List[float]:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return [*(axis * np.sin(angle / 2)), float(np.cos(angle / 2))]


def two_bone(joint_order=(0, 1), armature: bool = False, ubyte: bool = False, weight_type: str = "float",
             mode: int = 4, indexed: bool = True, two_sets: bool = False, matrix_node: bool = False) -> Builder:
    """A strip of 6 vertices along y skinned to a chain of two joints (root, child at y=1).

    Node 0 is the mesh, node 1 (or under an "Armature" node) the root joint "root", node 2 its
    child "tip". joint_order lists skin.joints (0 = root, 1 = tip) in the file's order.
    """
    b = Builder()
    pos = np.array([[-0.5, 0, 0], [0.5, 0, 0], [-0.5, 1, 0], [0.5, 1, 0], [-0.5, 2, 0], [0.5, 2, 0]], np.float32)
    tri = np.array([0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4])
    w_tip = np.array([0.0, 0.0, 0.5, 0.5, 1.0, 1.0])
    nodes_of = {0: 1, 1: 2}  # joint -> node
    if armature:
        b.node(name="mesh", mesh=0, skin=0, translation=[5.0, 0, 0])   # ignored (spec)
        arm = b.node(name="Armature", children=[2], rotation=quat([1, 0, 0], np.pi / 2), scale=[0.5, 0.5, 0.5],
                     translation=[0, 0, 1])
        nodes_of = {0: 2, 1: 3}
        b.json["scenes"][0]["nodes"] = [0, arm]
    else:
        b.node(name="mesh", mesh=0, skin=0, translation=[5.0, 0, 0])
        b.json["scenes"][0]["nodes"] = [0, 1]
    root_fields: Dict[str, Any] = {"name": "root", "children": [nodes_of[1]], "translation": [0.0, 0.25, 0.0]}
    if matrix_node:
        root_fields = {"name": "root", "children": [nodes_of[1]],
                       "matrix": [1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0, 0.25, 0, 1]}
    b.node(**root_fields)
    b.node(name="tip", translation=[0.0, 1.0, 0.0], rotation=quat([0, 0, 1], 0.3), scale=[1.0, 1.5, 1.0])
    slot = {j: k for k, j in enumerate(joint_order)}
    joints = np.zeros((6, 4), np.uint8 if ubyte else np.uint16)
    weights = np.zeros((6, 4))
    joints[:, 0], weights[:, 0] = slot[0], 1 - w_tip
    joints[:, 1], weights[:, 1] = slot[1], w_tip
    attrs: Dict[str, Any] = {"POSITION": b.accessor(pos, min=[-0.5, 0, 0], max=[0.5, 2, 0])}
    if two_sets:  # the tip's weight moves to a second set
        w2 = np.zeros((6, 4))
        j2 = np.zeros((6, 4), joints.dtype)
        w2[:, 0], j2[:, 0] = w_tip, slot[1]
        weights[:, 1] = 0
        attrs["JOINTS_1"] = b.accessor(j2, j2.dtype.name)
        attrs["WEIGHTS_1"] = b.accessor(w2, "float32")
    attrs["JOINTS_0"] = b.accessor(joints, joints.dtype.name)
    if weight_type == "float":
        attrs["WEIGHTS_0"] = b.accessor(weights, "float32")
    else:
        scale = 255 if weight_type == "uint8" else 65535
        attrs["WEIGHTS_0"] = b.accessor(np.round(weights * scale), weight_type, normalized=True)
    attrs["NORMAL"] = b.accessor(np.tile([0.0, 0.0, 1.0], (6, 1)))
    prim: Dict[str, Any] = {"attributes": attrs, "mode": mode}
    if mode == 4 and not indexed:
        # Non-indexed: the mesh's vertices are the triangles' corners (12 vertices).
        for k, acc in list(attrs.items()):
            a = b.json["accessors"][acc]
            src = _decode(b, acc)
            attrs[k] = b.accessor(src[tri], src.dtype.name, normalized=a.get("normalized", False))
    elif mode == 5:
        prim["indices"] = b.accessor(np.array([0, 1, 2, 3, 4, 5], np.uint16), "uint16")
    elif mode == 6:
        prim["indices"] = b.accessor(np.array([0, 1, 3, 5, 4, 2], np.uint16), "uint16")
    elif indexed:
        prim["indices"] = b.accessor(tri.astype(np.uint16), "uint16")
    b.json["meshes"].append({"primitives": [prim]})
    ibm = np.stack([np.linalg.inv(m) for m in two_bone_world(armature, matrix_node)])
    b.json["skins"].append({"joints": [nodes_of[j] for j in joint_order],
                            "inverseBindMatrices": b.accessor(ibm[list(joint_order)])})
    return b


def _decode(b: Builder, acc: int) -> np.ndarray:
    a = b.json["accessors"][acc]
    v = b.json["bufferViews"][a["bufferView"]]
    inv = {c: d for d, c in CTYPES.items()}
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
    raw = bytes(b.data[v["byteOffset"]: v["byteOffset"] + v["byteLength"]])
    return np.frombuffer(raw, inv[a["componentType"]]).reshape(a["count"], n)


def trs(t=(0, 0, 0), q=(0, 0, 0, 1), s=(1, 1, 1)) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * np.asarray(s, float)
    m[:3, 3] = t
    return m


def two_bone_world(armature: bool = False, matrix_node: bool = False) -> List[np.ndarray]:
    """The world transforms of (root, tip) in two_bone, computed by hand."""
    arm = trs((0, 0, 1), quat([1, 0, 0], np.pi / 2), (0.5, 0.5, 0.5)) if armature else np.eye(4)
    root = trs((0, 0.25, 0), s=(1, 2, 1)) if matrix_node else trs((0, 0.25, 0))
    tip = trs((0, 1, 0), quat([0, 0, 1], 0.3), (1, 1.5, 1))
    return [arm @ root, arm @ root @ tip]


def add_mesh(b: Builder, positions, triangles, joints=None, weights=None, name: Optional[str] = None,
             normals=None) -> int:
    """A mesh of one indexed triangle primitive: positions (V, 3), triangles (F, 3), and for a
    skinned mesh JOINTS_0 (V, 4) / WEIGHTS_0 (V, 4); returns its index in meshes."""
    pos = np.asarray(positions, np.float32)
    attrs: Dict[str, Any] = {"POSITION": b.accessor(pos, min=pos.min(0).tolist(), max=pos.max(0).tolist())}
    if joints is not None:
        attrs["JOINTS_0"] = b.accessor(np.asarray(joints, np.uint16), "uint16")
        attrs["WEIGHTS_0"] = b.accessor(np.asarray(weights, np.float32))
    if normals is not None:
        attrs["NORMAL"] = b.accessor(np.asarray(normals, np.float32))
    prim = {"attributes": attrs, "indices": b.accessor(np.asarray(triangles, np.uint16).reshape(-1), "uint16")}
    mesh: Dict[str, Any] = {"primitives": [prim]}
    if name:
        mesh["name"] = name
    return b.add("meshes", mesh)


def node_worlds(nodes: List[Dict[str, Any]], posed: Optional[Dict[int, np.ndarray]] = None) -> List[np.ndarray]:
    """Every node's world transform by the specification (world = parent world @ local, local
    from matrix or T @ R @ S), each node's local times posed[node] where given."""
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    posed = posed or {}

    def local(i: int) -> np.ndarray:
        n = nodes[i]
        if "matrix" in n:
            m = np.array(n["matrix"], float).reshape(4, 4).T
        else:
            m = trs(n.get("translation", (0, 0, 0)), n.get("rotation", (0, 0, 0, 1)), n.get("scale", (1, 1, 1)))
        return m @ posed[i] if i in posed else m

    out: List[Optional[np.ndarray]] = [None] * len(nodes)

    def world(i: int) -> np.ndarray:
        if out[i] is None:
            out[i] = local(i) if i not in parent else world(parent[i]) @ local(i)
        return out[i]  # type: ignore[return-value]

    return [world(i) for i in range(len(nodes))]
