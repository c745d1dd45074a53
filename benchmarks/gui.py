"""The GUI frame under Xvfb: pyskin-gui's own drag benchmark (a shoulder slider moved every
frame), run in a subprocess on a virtual screen."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from typing import Dict, Optional

from .cases import ROOT, SHARED_MODEL1

_LINE = re.compile(r"drag benchmark: (\d+) frames at (\d+)x(\d+): ([\d.]+) fps, per frame ([\d.]+) ms: "
                   r"skin ([\d.]+) ms, raster ([\d.]+) ms \((\d+)% of the frame\), gui\+upload ([\d.]+) ms")


def _run(display: str, model: str, size: str, *extra: str) -> Optional[Dict[str, float]]:
    env = dict(os.environ, DISPLAY=display)
    r = subprocess.run([sys.executable, "-m", "pyskin_gui.app", model, "--size", size, "--test-hook", "drag",
                        "--frames", "200", *extra], capture_output=True, text=True, env=env, timeout=300)
    m = _LINE.search(r.stdout)
    if not m:
        print(f"   (no result: {r.stdout[-300:]} {r.stderr[-300:]})")
        return None
    frames, w, h, fps, frame_ms, skin, raster, share, gui = m.groups()
    return {"view": f"{w}x{h}", "fps": float(fps), "frame_ms": float(frame_ms), "skin_ms": float(skin),
            "raster_ms": float(raster), "gui_upload_ms": float(gui), "pyskin_share": int(share) / 100.0,
            "rest_ms": float(frame_ms) - float(skin) - float(raster) - float(gui)}


def gui_figures() -> Optional[Dict[str, float]]:
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        print("\n== GUI frame: skipped (no Xvfb)")
        return None
    model = str(SHARED_MODEL1) if SHARED_MODEL1.with_suffix(".skel").is_file() else str(ROOT / "data" / "humanoid")
    display = ":93"
    server = subprocess.Popen([xvfb, display, "-screen", "0", "1600x900x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        print(f"\n== GUI frame under Xvfb (llvmpipe), slider dragged, {os.path.basename(model)}")
        # The window size that gives an 800x600 view (the joint panel and bars take the rest).
        sync = _run(display, model, "1193x688", "--sync-render")
        if sync:
            print(f"   baseline, drawn on the main thread (--sync-render): {sync['fps']:.1f} fps, "
                  f"{sync['frame_ms']:.1f} ms per frame")
        f = _run(display, model, "1193x688")
        if f:
            f["sync"] = sync
            print(f"   as the app runs (the next picture drawn by a worker during Dear PyGui's frame):")
            f["rest_ms"] = f["frame_ms"] - f["gui_upload_ms"]
            print(f"   view {f['view']}: {f['fps']:.1f} fps, {f['frame_ms']:.1f} ms per frame = Dear PyGui frame and "
                  f"texture upload {f['gui_upload_ms']:.1f} + the rest {f['rest_ms']:.1f} ms on the main thread; "
                  f"skin {f['skin_ms']:.2f} + raster {f['raster_ms']:.2f} ms on the worker meanwhile "
                  f"({f['pyskin_share']:.0%} of the frame)")
        return f
    finally:
        server.terminate()
        server.wait()
