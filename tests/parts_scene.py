"""A small whole scene for the app's Parts and Shape keys tests: the two_bone skinned strip
("Strip", skins[0]) and a square "Plate" with one morph target ("Plate/Lift", which raises
its top edge by 1) on a node "plate" under the joint "tip" (a rigid attachment)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from gltf_builder import add_mesh, two_bone


def write_parts_scene(path: Path) -> Path:
    b = two_bone()
    b.json["meshes"][0]["name"] = "Strip"
    square = [[0.5, 0, 0], [1.5, 0, 0], [0.5, 1, 0], [1.5, 1, 0]]
    plate = add_mesh(b, square, [[0, 1, 3], [0, 3, 2]], name="Plate", normals=[[0, 0, 1]] * 4)
    b.json["meshes"][plate]["primitives"][0]["targets"] = [
        {"POSITION": b.accessor(np.array([[0, 0, 0], [0, 0, 0], [0, 1, 0], [0, 1, 0]], np.float32))}]
    b.json["meshes"][plate]["extras"] = {"targetNames": ["Lift"]}
    node = b.node(name="plate", mesh=plate)
    b.json["nodes"][2]["children"] = [node]   # under "tip"
    return b.write(Path(path))
