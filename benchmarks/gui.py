"""The GUI frame under Xvfb, run in a subprocess on a virtual screen: a shoulder slider moved
every frame ("drag"), and a clip played on the timeline ("play", issue #11: >= 30 fps with no
frame over 50 ms at 800x600).

The scenarios are in this file too (the drag one used to be a hidden hook in the app): a
subprocess runs

    python -m benchmarks.gui MODEL WxH [--sync-render] [--frames N] [--scenario drag|play]

which builds the app through ``pyskin_gui.app.create_app``, waits until its window is laid
out and its first picture drawn, then either moves the slider through its callback every
frame, or plays a clip keyed on the model (Space, as a user would) and times every frame,
and prints one "drag benchmark: ..." or "play benchmark: ..." line.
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

WINDOW_FOR_800x600 = "1193x764"   # the window size whose 3D view is 800x600 (panel, bars and timeline take the rest)

_PLAY = re.compile(r"play benchmark: (\d+) frames at (\d+)x(\d+): ([\d.]+) fps, frame ms median ([\d.]+), "
                   r"p99 ([\d.]+), max ([\d.]+); ([\d.]+) s of wall time, the clip (\d+) ms off it")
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


def _run_play(display: str, model: str, size: str) -> Optional[Dict[str, float]]:
    env = dict(os.environ, DISPLAY=display)
    r = subprocess.run([sys.executable, "-m", "benchmarks.gui", model, size, "--frames", "300", "--scenario", "play"],
                       capture_output=True, text=True, env=env, timeout=300, cwd=ROOT)
    m = _PLAY.search(r.stdout)
    if not m:
        print(f"   (no result: {r.stdout[-300:]} {r.stderr[-300:]})")
        return None
    frames, w, h, fps, median, p99, worst, wall_s, drift = m.groups()
    return {"view": f"{w}x{h}", "fps": float(fps), "median_ms": float(median), "p99_ms": float(p99),
            "max_ms": float(worst), "wall_s": float(wall_s), "drift_ms": float(drift)}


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
        sync = _run(display, model, WINDOW_FOR_800x600, "--sync-render")
        if sync:
            print(f"   baseline, drawn on the main thread (--sync-render): {sync['fps']:.1f} fps, "
                  f"{sync['frame_ms']:.1f} ms per frame")
        f = _run(display, model, WINDOW_FOR_800x600)
        if f:
            f["sync"] = sync
            print(f"   as the app runs (the next picture drawn by a worker during Dear PyGui's frame):")
            f["rest_ms"] = f["frame_ms"] - f["gui_upload_ms"]
            print(f"   view {f['view']}: {f['fps']:.1f} fps, {f['frame_ms']:.1f} ms per frame = Dear PyGui frame and "
                  f"texture upload {f['gui_upload_ms']:.1f} + the rest {f['rest_ms']:.1f} ms on the main thread; "
                  f"skin {f['skin_ms']:.2f} + raster {f['raster_ms']:.2f} ms on the worker meanwhile "
                  f"({f['pyskin_share']:.0%} of the frame)")
        humanoid = str(ROOT / "data" / "humanoid")
        play = _run_play(display, humanoid, WINDOW_FOR_800x600)
        if f is not None:
            f["play"] = play
        if play:
            print(f"\n== GUI playback under Xvfb: the bundled humanoid, a keyed clip played (Space)")
            print(f"   view {play['view']}: {play['fps']:.1f} fps; frame ms median {play['median_ms']:.1f}, "
                  f"p99 {play['p99_ms']:.1f}, max {play['max_ms']:.1f}; after {play['wall_s']:.1f} s the clip is "
                  f"{play['drift_ms']:.0f} ms from where the wall clock puts it")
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


def play(model: str, size: str, frames: int = 300) -> str:
    """Key a 4-second clip on the model (five random poses), press Space and time ``frames``
    frames of playback; the result line."""
    import numpy as np
    import pyskin
    from pyskin_gui.app import create_app

    app = create_app([model, "--size", size])
    try:
        state = app.state
        rng = np.random.default_rng(5)
        poses = rng.uniform(-0.6, 0.6, (5, state.model.num_joints, 3))
        state.model.clips = [pyskin.Clip.from_poses(state.model, np.linspace(0.0, 4.0, 5), poses, "bench")]
        app.after_timeline_edit()
        state.select_clip(0)
        app.sync_widgets()
        app.run_until(lambda: app.layout_settled() and not app.viewport.needs_render(),
                      "the window to be laid out and its first picture drawn")
        app.timeline.toggle_play()   # what Space does
        times = []
        t_clip0, wall0 = state.clip_time, time.perf_counter()
        last = wall0
        for _ in range(frames):
            app.frame()
            now = time.perf_counter()
            times.append(1e3 * (now - last))
            last = now
        wall = last - wall0
        # Following the clock: where the clip is against where the wall time says (looping).
        moved = (state.clip_time - t_clip0) % 4.0
        drift = abs((wall % 4.0) - moved)
        drift = min(drift, 4.0 - drift)
        ms = np.array(times)
        return (f"play benchmark: {frames} frames at {app.viewport.width}x{app.viewport.height}: "
                f"{1e3 * frames / ms.sum():.1f} fps, frame ms median {np.median(ms):.1f}, "
                f"p99 {np.percentile(ms, 99):.1f}, max {ms.max():.1f}; {wall:.2f} s of wall time, the clip "
                f"{drift * 1e3:.0f} ms off it")
    finally:
        app.shutdown()


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.gui", description="pyskin-gui's drag benchmark "
                                "(one run; needs a display)")
    p.add_argument("model")
    p.add_argument("size", help="window size, WxH")
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--sync-render", action="store_true")
    p.add_argument("--scenario", choices=["drag", "play"], default="drag")
    args = p.parse_args(argv)
    if args.scenario == "play":
        print(play(args.model, args.size, args.frames))
    else:
        print(drag(args.model, args.size, args.frames, args.sync_render))
    return 0


if __name__ == "__main__":
    sys.exit(main())
