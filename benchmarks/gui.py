"""The GUI frame under Xvfb: a shoulder slider moved every frame, run in a subprocess on a
virtual screen.

The "drag" scenario itself is in this file too (it used to be a hidden hook in the app): a
subprocess runs

    python -m benchmarks.gui MODEL WxH [--sync-render] [--frames N]

which builds the app through ``pyskin_gui.app.create_app``, waits until its window is laid
out and its first picture drawn, then moves the slider through its callback every frame
and prints one "drag benchmark: ..." line.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import time
from typing import Dict, List, Optional

from .cases import ROOT, SHARED_MODEL1

_LINE = re.compile(r"drag benchmark: (\d+) frames at (\d+)x(\d+): ([\d.]+) fps, per frame ([\d.]+) ms: "
                   r"skin ([\d.]+) ms, raster ([\d.]+) ms \((\d+)% of the frame\), gui\+upload ([\d.]+) ms")


def _run(display: str, model: str, size: str, *extra: str) -> Optional[Dict[str, float]]:
    env = dict(os.environ, DISPLAY=display)
    r = subprocess.run([sys.executable, "-m", "benchmarks.gui", model, size, "--frames", "200", *extra],
                       capture_output=True, text=True, env=env, timeout=300, cwd=ROOT)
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


# -- the drag scenario (runs in the subprocess) ---------------------------------------------------

def drag(model: str, size: str, frames: int = 200, sync_render: bool = False) -> str:
    """Move the left shoulder's Z slider every frame for ``frames`` frames; the result line."""
    import dearpygui.dearpygui as dpg
    from pyskin_gui.app import create_app

    app = create_app([model, "--size", size] + (["--sync-render"] if sync_render else []))
    try:
        app.run_until(lambda: app.layout_settled() and not app.viewport.needs_render(),
                      "the window to be laid out and its first picture drawn")
        slider = app.panel.angle_widgets(5, 2)[0]
        callback, user_data = dpg.get_item_callback(slider), dpg.get_item_user_data(slider)
        skin = raster = gui = 0.0
        start = time.perf_counter()
        for i in range(frames):
            value = -80.0 * math.sin(i / 15.0)
            dpg.set_value(slider, value)
            callback(slider, value, user_data)   # what Dear PyGui calls when the slider moves
            app.frame()
            skin += app.viewport.times.skin
            raster += app.viewport.times.raster
            gui += app.gui_ms
        total = 1e3 * (time.perf_counter() - start)
        return (f"drag benchmark: {frames} frames at {app.viewport.width}x{app.viewport.height}: "
                f"{1e3 * frames / total:.1f} fps, per frame {total / frames:.1f} ms: skin {skin / frames:.2f} ms, "
                f"raster {raster / frames:.2f} ms ({100 * (skin + raster) / total:.0f}% of the frame), "
                f"gui+upload {gui / frames:.1f} ms")
    finally:
        app.shutdown()


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.gui", description="pyskin-gui's drag benchmark "
                                "(one run; needs a display)")
    p.add_argument("model")
    p.add_argument("size", help="window size, WxH")
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--sync-render", action="store_true")
    args = p.parse_args(argv)
    print(drag(args.model, args.size, args.frames, args.sync_render))
    return 0


if __name__ == "__main__":
    sys.exit(main())
