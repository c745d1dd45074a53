"""The GUI frame under Xvfb, run in a subprocess on a virtual screen: a shoulder slider moved
every frame ("drag"), and a clip played on the timeline ("play", issue #11: >= 30 fps with no
frame over 50 ms at 800x600).

A third scenario, "character" (issue #24), drags a slider on a realistic character of
26,672 vertices and 53,336 triangles (two copies of the course's Model1 side by side, built
here and written by pyskin.save_gltf), then lets go and switches display and colour modes:
fps while dragging and idle, pyskin's part of each picture (skin + raster + the float
texture), the divisor the adaptive view chose, and the longest frame after each switch.

The scenarios are in this file too (the drag one used to be a hidden hook in the app): a
subprocess runs

    python -m benchmarks.gui MODEL WxH [--sync-render] [--frames N] [--scenario drag|play|character]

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

DRAG_FPS, PYSKIN_MS, SWITCH_MS = 30.0, 10.0, 100.0   # issue #24's targets for the character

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


_CHARACTER = re.compile(r"character benchmark: (\d+) vertices, (\d+) triangles at (\d+)x(\d+): dragging ([\d.]+) fps, "
                        r"pyskin ([\d.]+) ms median, ([\d.]+) p90 per picture, divisors (\S+); idle ([\d.]+) fps, "
                        r"full picture ([\d.]+) ms after letting go, pyskin ([\d.]+) ms for it, "
                        r"same as a plain viewport (\w+); gui\+upload ([\d.]+) ms dragging, ([\d.]+) idle; "
                        r"longest frame after a mode switch ([\d.]+) ms, after a colour switch ([\d.]+) ms")


def write_character(directory: str) -> str:
    """Two copies of the course's Model1 side by side as one .glb (a forest of two skeletons):
    a character-sized mesh with real surfaces, unlike random faces. Returns its path."""
    import numpy as np
    import pyskin

    m = pyskin.load_model(str(SHARED_MODEL1) if SHARED_MODEL1.with_suffix(".skel").is_file()
                          else str(ROOT / "data" / "humanoid"))
    J, V = m.num_joints, m.num_vertices
    verts = m.bind_vertices
    shift = np.array([1.1 * float(np.ptp(verts[:, 0])), 0.0, 0.0])
    rest = m.rest_local
    rest2 = rest.copy()
    rest2[0, :3, 3] += shift
    offsets, joints, weights = m.weights_sparse()
    two = pyskin.Model.from_arrays(
        np.concatenate([m.parents, np.where(m.parents < 0, -1, m.parents + J)]), np.concatenate([rest, rest2]),
        np.concatenate([verts, verts + shift]), np.concatenate([m.faces, m.faces + V]),
        (np.concatenate([offsets, offsets[1:] + offsets[-1]]), np.concatenate([joints, joints + J]),
         np.concatenate([weights, weights])), name="two figures")
    path = os.path.join(directory, "two_figures.glb")
    pyskin.save_gltf(path, two)
    return path


def _run_character(display: str, model: str, size: str, *extra: str) -> Optional[Dict[str, object]]:
    env = dict(os.environ, DISPLAY=display)
    r = subprocess.run([sys.executable, "-m", "benchmarks.gui", model, size, "--frames", "150",
                        "--scenario", "character", *extra], capture_output=True, text=True, env=env, timeout=600,
                       cwd=ROOT)
    m = _CHARACTER.search(r.stdout)
    if not m:
        print(f"   (no result: {r.stdout[-300:]} {r.stderr[-300:]})")
        return None
    g = m.groups()
    return {"vertices": int(g[0]), "triangles": int(g[1]), "view": f"{g[2]}x{g[3]}", "drag_fps": float(g[4]),
            "pyskin_ms": float(g[5]), "pyskin_p90_ms": float(g[6]), "divisors": g[7], "idle_fps": float(g[8]),
            "refine_ms": float(g[9]), "full_pyskin_ms": float(g[10]), "same_as_offscreen": g[11] == "yes",
            "gui_drag_ms": float(g[12]), "gui_idle_ms": float(g[13]),
            "mode_switch_ms": float(g[14]), "colour_switch_ms": float(g[15])}


def character_figures(display: str) -> Optional[Dict[str, object]]:
    """The character scenario with PASS/MISS against issue #24's targets (printed, not asserted)."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = write_character(tmp)
        fixed = _run_character(display, path, WINDOW_FOR_800x600, "--no-adaptive")
        c = _run_character(display, path, WINDOW_FOR_800x600)
    if c is None:
        return None
    c["fixed"] = fixed
    load = os.getloadavg()[0]
    print(f"\n== GUI, a {c['vertices']}-vertex, {c['triangles']}-triangle character (two Model1 side by side), "
          f"slider dragged, view {c['view']} (load average {load:.1f})")
    print(f"   dragging: {c['drag_fps']:.1f} fps; pyskin's part per picture {c['pyskin_ms']:.1f} ms median, "
          f"{c['pyskin_p90_ms']:.1f} ms p90 (skin + raster + float texture); pictures at 1/divisor: {c['divisors']}")
    print(f"   idle: {c['idle_fps']:.1f} fps (nothing changing, no idle throttle); the full-size picture on screen "
          f"{c['refine_ms']:.0f} ms after letting go, its pyskin part {c['full_pyskin_ms']:.1f} ms, "
          f"the same bits as a viewport without adaptive resolution: {'yes' if c['same_as_offscreen'] else 'NO'}")
    print(f"   Dear PyGui's frame (llvmpipe, incl. the texture upload) {c['gui_drag_ms']:.0f} ms dragging (a coarse "
          f"texture), {c['gui_idle_ms']:.0f} ms idle (full size)")
    print(f"   longest frame after a display-mode switch {c['mode_switch_ms']:.0f} ms, after a colour switch "
          f"{c['colour_switch_ms']:.0f} ms")
    if fixed:
        print(f"   the same drag always at full size (--no-adaptive, the run before): {fixed['drag_fps']:.1f} fps, "
              f"pyskin {fixed['pyskin_ms']:.1f} ms median per picture, Dear PyGui {fixed['gui_drag_ms']:.0f} ms")
    for name, ok, detail in (
            (f">= {DRAG_FPS:.0f} fps while dragging", c["drag_fps"] >= DRAG_FPS, f"{c['drag_fps']:.1f} fps"),
            (f"pyskin's part <= {PYSKIN_MS:.0f} ms while dragging", c["pyskin_ms"] <= PYSKIN_MS,
             f"{c['pyskin_ms']:.1f} ms median"),
            (f"no frame over {SWITCH_MS:.0f} ms after a mode or colour switch",
             max(c["mode_switch_ms"], c["colour_switch_ms"]) <= SWITCH_MS,
             f"{max(c['mode_switch_ms'], c['colour_switch_ms']):.0f} ms"),
            ("the idle picture is full size and the same as without adaptive resolution", c["same_as_offscreen"],
             "")):
        print(f"   {'PASS' if ok else 'MISS'}  {name}{': ' + detail if detail else ''}")
    return c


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
        character = character_figures(display)
        if f is not None:
            f["character"] = character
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


def character(model: str, size: str, frames: int = 150, adaptive: bool = True) -> str:
    """Drag a shoulder slider for ``frames`` frames, let go, then switch the display mode and
    the colour mode; the result line (see _CHARACTER)."""
    import dearpygui.dearpygui as dpg
    import numpy as np
    from pyskin_gui.app import create_app
    from pyskin_gui.panels import COLOR_LABELS, DISPLAY_LABELS
    from pyskin_gui.state import ColorMode, DisplayMode
    from pyskin_gui.viewport import Viewport

    app = create_app([model, "--size", size])
    app.throttle_when_idle = False   # idle fps is the loop's own, not the idle sleep's
    vp = app.viewport
    vp.adaptive = adaptive
    try:
        def settle() -> None:
            app.run_until(lambda: app.layout_settled() and not vp.needs_render() and vp._job is None,
                          "the window to be laid out and its picture drawn")

        gui_ms: List[float] = []

        def timed(n: int) -> List[float]:
            out, last = [], time.perf_counter()
            for _ in range(n):
                app.frame()
                now = time.perf_counter()
                out.append(1e3 * (now - last))
                gui_ms.append(app.gui_ms)
                last = now
            return out

        settle()
        slider = app.panel.angle_widgets(5, 2)[0]
        callback, user_data = dpg.get_item_callback(slider), dpg.get_item_user_data(slider)
        costs, divisors = [], []
        start = time.perf_counter()
        for i in range(frames):
            value = -80.0 * math.sin(i / 15.0)
            dpg.set_value(slider, value)
            callback(slider, value, user_data)   # what Dear PyGui calls when the slider moves
            seen = vp.frames_rendered
            app.frame()
            gui_ms.append(app.gui_ms)
            if vp.frames_rendered != seen:
                costs.append(vp.times.skin + vp.times.raster)
                divisors.append(vp.times.divisor)
        drag_s = time.perf_counter() - start
        # Let go: frames until the full-size picture is shown.
        let_go = time.perf_counter()
        app.run_until(lambda: not vp.needs_render() and vp._job is None and vp.divisor == 1,
                      "the full-size picture after the drag")
        refine_ms = 1e3 * (time.perf_counter() - let_go)
        full_ms = vp.times.skin + vp.times.raster
        state = app.state
        plain = Viewport(state, vp.width, vp.height)   # not adaptive: the picture as before issue #24
        plain.render()
        same = vp.texture_size == (vp.width, vp.height) and np.array_equal(vp.image(), plain.image())
        gui_drag = float(np.median(gui_ms))
        gui_ms.clear()
        idle = timed(30)
        gui_idle = float(np.median(gui_ms))

        def switch(item: str, label: str) -> float:
            dpg.set_value(item, label)
            dpg.get_item_callback(item)(item, label, dpg.get_item_user_data(item))
            return max(timed(10))

        mode_ms = max(switch("display", DISPLAY_LABELS[m]) for m in (DisplayMode.WIREFRAME, DisplayMode.BOTH,
                                                                      DisplayMode.MESH))
        colour_ms = max(switch("color_mode", COLOR_LABELS[c]) for c in (ColorMode.INFLUENCES, ColorMode.DISTORTION_LBS,
                                                                         ColorMode.SURFACE))
        counts = {d: divisors.count(d) for d in sorted(set(divisors))}
        m = state.model
        return (f"character benchmark: {m.num_vertices} vertices, {m.num_faces} triangles at {vp.width}x{vp.height}: "
                f"dragging {frames / drag_s:.1f} fps, pyskin {np.median(costs):.2f} ms median, "
                f"{np.percentile(costs, 90):.2f} p90 per picture, divisors "
                f"{','.join(f'{d}:{n}' for d, n in counts.items())}; idle {1e3 / np.mean(idle):.1f} fps, "
                f"full picture {refine_ms:.0f} ms after letting go, pyskin {full_ms:.2f} ms for it, "
                f"same as a plain viewport {'yes' if same else 'no'}; gui+upload {gui_drag:.1f} ms dragging, "
                f"{gui_idle:.1f} idle; longest frame after a mode switch {mode_ms:.0f} ms, "
                f"after a colour switch {colour_ms:.0f} ms")
    finally:
        app.shutdown()


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.gui", description="pyskin-gui's drag benchmark "
                                "(one run; needs a display)")
    p.add_argument("model")
    p.add_argument("size", help="window size, WxH")
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--sync-render", action="store_true")
    p.add_argument("--no-adaptive", action="store_true", help="character: always draw at full size")
    p.add_argument("--scenario", choices=["drag", "play", "character"], default="drag")
    args = p.parse_args(argv)
    if args.scenario == "character":
        print(character(args.model, args.size, args.frames, adaptive=not args.no_adaptive))
    elif args.scenario == "play":
        print(play(args.model, args.size, args.frames))
    else:
        print(drag(args.model, args.size, args.frames, args.sync_render))
    return 0


if __name__ == "__main__":
    sys.exit(main())
