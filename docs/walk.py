"""Makes docs/walk.png: the bundled humanoid walking with the shared Mixamo motion capture,
retargeted by joint names (the README's example). Run from the repository, beside ../shared:

    .venv/bin/python docs/walk.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import pyskin
from pyskin.render import render

HERE = Path(__file__).resolve().parent
BVH = HERE.parent.parent / "shared" / "data" / "bvh" / "mixamo_walk.bvh"

# humanoid joint -> Mixamo joint (the Mixamo rig has more joints: hands, toes, eyes stay unmatched)
MIXAMO = {"root": "Hips", "spine": "Spine1", "neck": "Neck", "head": "Head",
          "l_clavicle": "LeftShoulder", "l_shoulder": "LeftArm", "l_elbow": "LeftForeArm", "l_wrist": "LeftHand",
          "r_clavicle": "RightShoulder", "r_shoulder": "RightArm", "r_elbow": "RightForeArm", "r_wrist": "RightHand",
          "l_hip": "LeftUpLeg", "l_knee": "LeftLeg", "l_ankle": "LeftFoot",
          "r_hip": "RightUpLeg", "r_knee": "RightLeg", "r_ankle": "RightFoot"}


def main() -> int:
    if not BVH.is_file():
        print(f"docs/walk.py needs {BVH}", file=sys.stderr)
        return 1
    walk = pyskin.load_model(BVH)
    human = pyskin.load_model("humanoid")
    result = pyskin.retarget(walk.clips[0], walk, human, names={k: "mixamorig:" + v for k, v in MIXAMO.items()})
    clip = result.clip
    frames = []
    for t in np.linspace(clip.start, clip.end, 7)[:-1]:   # it walks ahead, turns and walks back
        human.set_local_transforms(clip.sample(t))
        camera = pyskin.Camera(yaw=np.radians(70), pitch=np.radians(5))
        v = human.skin("lbs")
        camera.fit(v.min(axis=0), v.max(axis=0), 200 / 300)
        frames.append(render(human, 200, 300, camera))
    from PIL import Image
    Image.fromarray(np.concatenate(frames, axis=1)).save(HERE / "walk.png")
    print(f"wrote docs/walk.png; unmatched humanoid joints: {result.unmatched_target or 'none'}, "
          f"root motion scaled by {result.scale:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
