"""pyskin-gui: pose a skinned model with sliders and watch it in a software-rendered view.

This is the entry point: the command line, the display check, and ``create_app``, which
builds the window from command-line arguments without running it (the GUI tests and the
frame-rate benchmark start the app that way and drive it through its public methods). The
window is ``pyskin_gui.window``; controls are in docs/app.md.

    pyskin-gui [MODEL] [--size WxH] [--frames N --screenshot PATH]

With no display the app prints one line and exits with code 2.
"""
from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import os
import sys
from typing import List, Optional, Sequence, Tuple, Union

import pyskin
from pyskin.cli import parse_rotation, parse_size

from .state import AppState, ColorMode, DisplayMode, Method, ModelLibrary
from .window import App

__all__ = ["main", "build_arg_parser", "display_problem", "create_app", "CannotStart", "App"]


class CannotStart(Exception):
    """The app cannot open its window; ``exit_code`` is what ``main`` returns (2: no display,
    1: no model to show)."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code


# -- start-up checks ----------------------------------------------------------------------------

def display_problem() -> Optional[str]:
    """Why no window can be opened (None if one can). Dear PyGui aborts the process when it
    cannot reach a display, so this is checked first."""
    if not sys.platform.startswith("linux"):
        return None
    if os.environ.get("WAYLAND_DISPLAY"):
        return None
    name = os.environ.get("DISPLAY")
    if not name:
        return "DISPLAY is not set"
    lib = ctypes.util.find_library("X11")
    if lib is None:
        return None  # cannot check; let Dear PyGui try
    x11 = ctypes.CDLL(lib)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = x11.XOpenDisplay(name.encode())
    if not handle:
        return f"cannot open X display {name!r}"
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(handle)
    return None


def _size(text: str) -> Tuple[int, int]:
    return parse_size(text, smallest=(400, 300), example="1280x800")


def build_arg_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pyskin-gui", description="Pose a skinned model (MIT 6.837 SSD) interactively.")
    p.add_argument("model", nargs="?", help="model stem, any of its .skel/.obj/.attach files, a .gltf/.glb file "
                                            "or a .bvh file (default: the bundled humanoid)")
    p.add_argument("--size", type=_size, default=(1280, 800), metavar="WxH", help="window size (default 1280x800)")
    p.add_argument("--frames", type=int, metavar="N", help="render N frames, then exit (scripting)")
    p.add_argument("--screenshot", metavar="PATH",
                   help="save the window as a PNG after the frames (default 10) and exit")
    p.add_argument("--select", type=int, metavar="J", help="select joint J at start")
    p.add_argument("--display", choices=[m.value for m in DisplayMode], help="what to show at start")
    p.add_argument("--color", choices=[m.value for m in ColorMode], help="mesh colouring at start")
    p.add_argument("--method", choices=[m.value for m in Method], help="skinning method at start")
    p.add_argument("--pose", metavar="JSON", help="load this pose file at start")
    p.add_argument("--rot", action="append", type=parse_rotation, default=[], metavar="J=rx,ry,rz",
                   help="rotate joint J by Euler angles in degrees at start (after --pose); repeatable")
    p.add_argument("--sync-render", action="store_true",
                   help="draw the view on the main thread (by default a worker draws the next picture "
                        "while Dear PyGui draws the window)")
    return p


# -- building the app ---------------------------------------------------------------------------

def create_app(argv: Union[Sequence[str], argparse.Namespace, None] = None) -> App:
    """The app for a command line (a list of arguments as for ``pyskin-gui``, or parsed ones),
    with its window built and shown, before its first frame. Run it with ``app.run()`` or
    ``app.frame()``; end with ``app.shutdown()``. One per process (Dear PyGui's rule).

    Raises CannotStart when there is no display or no model to show. A model, pose file or
    joint that cannot be used is reported in the error dialog instead (the bundled humanoid
    is shown when the model asked for cannot be loaded).
    """
    args = argv if isinstance(argv, argparse.Namespace) else build_arg_parser().parse_args(argv)
    problem = display_problem()
    if problem is not None:
        raise CannotStart(f"no display ({problem}); run it on a desktop or under xvfb-run", 2)

    state = AppState(ModelLibrary(), aspect=4.0 / 3.0)
    startup_error = None
    try:
        if args.model:
            state.open_model(args.model)
        else:
            bundled = state.library.find_name("humanoid")
            if bundled is None:
                raise FileNotFoundError("the bundled humanoid is missing from this pyskin installation (pyskin.data)")
            state.switch_to(bundled)
    except (pyskin.ParseError, OSError) as e:
        startup_error = str(e)
        print(f"pyskin-gui: {e}", file=sys.stderr)
        fallback = state.library.find_name("humanoid")
        if fallback is None or args.model is None:
            raise CannotStart(str(e), 1) from None
        state.switch_to(fallback)
    if args.select is not None:
        state.select(args.select)
    if args.display:
        state.set_display(DisplayMode(args.display))
    if args.color:
        state.set_color_mode(ColorMode(args.color))
    if args.method:
        state.set_method(Method(args.method))
    if args.pose:
        try:
            state.load_pose(args.pose)
        except (pyskin.ParseError, OSError) as e:
            startup_error = str(e)
    try:
        for j, *angles in args.rot:
            for axis, a in enumerate(angles):
                state.set_angle(j, axis, a)
    except IndexError as e:
        startup_error = str(e)

    app = App(state, args.size)
    app.async_render = not args.sync_render
    app.build()
    if startup_error:
        app.show_error("Could not open what was asked for", startup_error)
    if state.selected_joint is not None:
        app.scroll_to_joint(state.selected_joint)
    return app


# -- entry point ----------------------------------------------------------------------------------

def main(argv: Optional[List[str]] = None) -> int:
    args = build_arg_parser().parse_args(argv)
    if args.screenshot and args.frames is None:
        args.frames = 10
    try:
        app = create_app(args)
    except CannotStart as e:
        if e.exit_code == 2:   # the model errors were printed as they happened
            print(f"pyskin-gui: {e}", file=sys.stderr)
        return e.exit_code
    try:
        return app.run(frames=args.frames, screenshot=args.screenshot)
    finally:
        app.shutdown()


if __name__ == "__main__":
    sys.exit(main())
