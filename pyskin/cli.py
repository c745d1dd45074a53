"""The ``pyskin`` command line: ``info``, ``pose`` and ``render``."""
from __future__ import annotations

import argparse
import math
import sys
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import data
from .model import Model, load_model, save_obj
from .render import add_render_parser

__all__ = ["main", "parse_rotation", "apply_rotations", "weight_report"]


def model_help() -> str:
    """The help text of a MODEL argument: what names a model, with the bundled names."""
    return f"model stem, any of its .skel/.obj/.attach files, or a bundled model ({', '.join(data.names())})"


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


def apply_rotations(model: Model, rotations: Sequence[Tuple[int, float, float, float]]) -> None:
    """Set each (joint, rx, ry, rz) on the model; IndexError names a bad joint."""
    for j, rx, ry, rz in rotations:
        model.set_rotation(j, rx, ry, rz)


def weight_report(model: Model) -> List[str]:
    """Lines describing the model's weights: renormalised rows, influences, unused joints."""
    offsets, joints, weights = model.weights_sparse()
    counts = np.diff(offsets.astype(np.int64))
    used = np.zeros(model.num_joints, bool)
    used[joints] = True
    unused = [j for j in range(1, model.num_joints) if not used[j]]
    return [
        f"rows renormalised: {model.rows_renormalised} of {model.num_vertices} "
        f"(largest |sum - 1| before: {model.max_row_error:.3g})",
        f"influences per vertex: max {int(counts.max())}, mean {counts.mean():.2f}",
        "unused joints: " + (", ".join(map(str, unused)) if unused else "none")
        + " (the root, joint 0, never has weight)",
    ]


def _info(args: argparse.Namespace) -> int:
    model = load_model(args.model)
    lo, hi = model.bounds()
    print(f"model: {model.name} ({model.paths['skel'].parent})")
    print(f"joints: {model.num_joints}, vertices: {model.num_vertices}, triangles: {model.num_faces}")
    print(f"bounds: min {np.array2string(lo, precision=4)} max {np.array2string(hi, precision=4)}")
    for line in weight_report(model):
        print(line)
    return 0


def _pose(args: argparse.Namespace) -> int:
    model = load_model(args.model)
    apply_rotations(model, args.rot)
    save_obj(args.output, model.skin(args.method), model.faces)
    print(f"wrote {args.output} ({model.num_vertices} vertices, {model.num_faces} triangles, {args.method})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pyskin", description="Pose skeletons and skin meshes (MIT 6.837 SSD).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("info", help="print counts, bounds and a weight report")
    p.add_argument("model", help=model_help())
    p.set_defaults(func=_info)

    p = sub.add_parser("pose", help="pose a model and write the skinned mesh as OBJ")
    p.add_argument("model", help=model_help())
    p.add_argument("--rot", action="append", type=parse_rotation, default=[], metavar="J=rx,ry,rz",
                   help="rotate joint J by Euler angles in degrees (R = Rx Ry Rz); repeatable")
    p.add_argument("--method", choices=["lbs", "dqs"], default="lbs", help="skinning method (default lbs)")
    p.add_argument("-o", "--output", required=True, help="output .obj path")
    p.set_defaults(func=_pose)

    add_render_parser(sub)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (OSError, ValueError, IndexError) as e:  # ParseError is a ValueError
        print(f"pyskin {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
