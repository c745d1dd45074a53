"""The app's window: builds the widgets once, runs the frame loop, keeps the view in sync.

The parts of the window are in ``panels`` (joint panel, toolbar) and ``menus`` (menu bar and
dialogs); the logic is in ``state`` and ``viewport``, which do not import Dear PyGui.

Waiting in this module is for states, never for a number of frames or a time: Dear PyGui
shows a changed texture a frame or two late, lays a resized window out over a few frames
and fades a modal dialog's dimming in over a sixth of a second, so ``capture`` runs frames
until the screen shows what it should (within a bound, then it raises).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, List, Optional, Tuple

import dearpygui.dearpygui as dpg
import numpy as np

import pyskin

from .export_dialog import ExportDialog
from .library_window import LibraryWindow
from .menus import ERROR_DIALOG, Menus
from .panels import JointPanel, Toolbar
from .parts_panel import PartsPanel
from .shape_keys_panel import ShapeKeysPanel
from .state import AppState, ModelEntry, joint_label
from .theme import NO_PADDING, build_fonts_and_themes
from .timeline_panel import TIMELINE_HEIGHT, TimelinePanel
from .viewport import MIN_SIZE, Viewport
from .weights_dialog import WeightsDialog

__all__ = ["App", "NotSettledError", "SETTLE_FRAME_LIMIT", "LEFT_WIDTH"]

LEFT_WIDTH = 370
STATUS_HEIGHT = 26
ORBIT_PER_PIXEL = 0.008      # radians
ZOOM_PER_NOTCH = 1.12
IDLE_AFTER_S = 0.5           # no input and nothing re-rendered for this long: idle
IDLE_SLEEP_S = 0.03          # then sleep this much per frame (Dear PyGui re-uploads the texture
                             # every frame, so an idle loop at full speed would burn a core)
SETTLE_FRAME_LIMIT = 300     # frames to wait for a state before giving up (about 6 s at 50 fps;
                             # a settled window takes a handful, a modal's fade-in a sixth of a second)
VIEW_DRAG, IK_DRAG, PIN_PRESS = "view", "ik", "pin"   # what a press in the 3D view started
STILL_GRABS = 3              # a dimmed screen counts as faded in once this many grabs in a row agree


class NotSettledError(RuntimeError):
    """A state the window was waiting for did not come within the frame limit."""


@dataclass
class _Grab:
    pixels: np.ndarray   # (H, W, 3) uint8, the window as it was at the end of one frame
    modal: bool          # the error dialog was already on screen when it was taken


class App:
    """Builds the widgets once, then keeps them in sync with an AppState."""

    def __init__(self, state: AppState, window_size: Tuple[int, int]) -> None:
        self.state = state
        self.window_size = window_size
        self.viewport = Viewport(state, window_size[0] - LEFT_WIDTH - 24, window_size[1] - 120 - TIMELINE_HEIGHT)
        self.panel = JointPanel(state, after_edit=self.after_pose_edit)
        self.timeline = TimelinePanel(state, after_edit=self.after_timeline_edit)
        self.toolbar = Toolbar(state, fit=self.fit, reset_pose=self.reset_pose)
        self.parts_panel = PartsPanel(state)
        self.shape_keys = ShapeKeysPanel(state, after_edit=self.after_pose_edit)
        self.menus = Menus(self)
        self.export_dialog = ExportDialog(self)
        self.library_window = LibraryWindow(self)
        self.weights_dialog = WeightsDialog(self)
        self.async_render = True   # draw the next picture on a worker while Dear PyGui draws
        self.frame_ms = 0.0        # smoothed wall time per frame
        self.gui_ms = 0.0          # smoothed Dear PyGui frame (includes the texture upload)
        self.frames = 0            # frames run so far
        self.throttle_when_idle = True
        self.quit_requested = False
        self._last_frame = time.perf_counter()
        self._drag: Optional[Tuple[int, Tuple[float, float], str]] = None   # (button, last mouse, kind)
        self._texture: Optional[int] = None
        self._texture_size: Tuple[int, int] = (0, 0)   # the raw texture's (width, height)
        self._bound: Optional[np.ndarray] = None   # the buffer the raw texture reads
        self.viewport.adaptive = True   # coarse pictures while dragging when frames cost too much
        self._status_text = ""
        self._last_activity = time.perf_counter()
        self._last_mouse: Tuple[float, float] = (0.0, 0.0)

    # -- building ---------------------------------------------------------------------------
    def build(self) -> None:
        """Create the Dear PyGui context, every widget and the window (one App per process)."""
        dpg.create_context()
        dpg.configure_app(manual_callback_management=True)
        build_fonts_and_themes()
        dpg.add_texture_registry(tag="textures")
        self._texture = dpg.add_raw_texture(self.viewport.width, self.viewport.height, self.viewport.texture,
                                            format=dpg.mvFormat_Float_rgba, parent="textures")
        self._texture_size = self.viewport.texture_size
        self._bound = self.viewport.texture
        with dpg.handler_registry():
            dpg.add_mouse_wheel_handler(callback=self._on_wheel)
            dpg.add_key_press_handler(dpg.mvKey_F, callback=lambda: self._shortcut(self.fit))
            dpg.add_key_press_handler(dpg.mvKey_Spacebar, callback=lambda: self._shortcut(self.timeline.toggle_play))
            dpg.add_key_press_handler(dpg.mvKey_K, callback=lambda: self._shortcut(self.timeline.key_pose))
            dpg.add_key_press_handler(dpg.mvKey_Delete, callback=lambda: self._shortcut(self.timeline.delete_key))
            dpg.add_key_press_handler(dpg.mvKey_Left, callback=lambda: self._shortcut(self._left))
            dpg.add_key_press_handler(dpg.mvKey_Right, callback=lambda: self._shortcut(self._right))
            dpg.add_key_press_handler(dpg.mvKey_Z, callback=lambda: self._shortcut(self._undo_key))
            dpg.add_key_press_handler(dpg.mvKey_C, callback=lambda: self._shortcut(self._copy_key))
            dpg.add_key_press_handler(dpg.mvKey_V, callback=lambda: self._shortcut(self._paste_key))

        with dpg.window(tag="main", no_scrollbar=True):
            self.menus.build_menu_bar()
            self.toolbar.build()
            with dpg.group(horizontal=True):
                with dpg.group():   # a scene's parts and shape keys above the joints (each hidden when not needed)
                    dpg.add_child_window(tag=self.parts_panel.parent, width=LEFT_WIDTH, height=60, border=True,
                                         show=False)
                    dpg.add_child_window(tag=self.shape_keys.parent, width=LEFT_WIDTH, height=60, border=True,
                                         show=False)
                    dpg.add_child_window(tag=self.panel.parent, width=LEFT_WIDTH, height=-STATUS_HEIGHT, border=True)
                with dpg.group():
                    with dpg.child_window(tag="view", width=-1, height=-STATUS_HEIGHT - TIMELINE_HEIGHT, border=False,
                                          no_scrollbar=True, no_scroll_with_mouse=True):
                        dpg.add_image(self._texture, tag="image", width=self.viewport.width,
                                      height=self.viewport.height)
                    dpg.add_child_window(tag=self.timeline.parent, width=-1, height=TIMELINE_HEIGHT - 4, border=True,
                                         no_scrollbar=True)
            dpg.add_text("", tag="status")
        dpg.bind_item_theme("view", NO_PADDING)
        self.menus.build_dialogs()
        self.export_dialog.build()
        self.library_window.build()
        self.weights_dialog.build()
        self.panel.build()
        self.parts_panel.build()
        self.shape_keys.build()
        self.timeline.build()
        self.sync_widgets()

        dpg.create_viewport(title="pyskin - posing", width=self.window_size[0], height=self.window_size[1],
                            vsync=False)
        dpg.setup_dearpygui()
        dpg.show_viewport()
        dpg.set_primary_window("main", True)

    def sync_widgets(self) -> None:
        """Push the state into every widget (after a model switch or a pose load)."""
        self.panel.sync()
        self.parts_panel.sync()
        self.shape_keys.sync()
        self.timeline.sync()
        self.toolbar.sync()
        self.menus.rebuild_models_menu()

    def after_pose_edit(self) -> None:
        """A slider moved (which pauses a playing clip): the timeline shows it."""
        self.timeline.sync()

    def after_timeline_edit(self) -> None:
        """The timeline moved the pose or changed the clips: every slider and the timeline."""
        self.panel.sync()
        self.shape_keys.sync()
        self.timeline.sync()

    # -- shortcuts --------------------------------------------------------------------------
    def _typing(self) -> bool:
        """A text or number box has the keyboard (its keys are not shortcuts then): any input box
        (the joint filter, the fps and range boxes, the export window's file name, ...) or a
        slider typed into."""
        return any(dpg.get_item_type(t).startswith("mvAppItemType::mvInput") and dpg.is_item_active(t)
                   for t in dpg.get_all_items()) or self.panel.typing()

    def _shortcut(self, action: Callable[[], object]) -> None:
        if not self._typing() and not dpg.is_item_shown(ERROR_DIALOG):
            action()

    @staticmethod
    def _ctrl() -> bool:
        return dpg.is_key_down(dpg.mvKey_LControl) or dpg.is_key_down(dpg.mvKey_RControl)

    @staticmethod
    def _shift() -> bool:
        return dpg.is_key_down(dpg.mvKey_LShift) or dpg.is_key_down(dpg.mvKey_RShift)

    def _left(self) -> None:
        self._arrow(-1)

    def _right(self) -> None:
        self._arrow(1)

    def _arrow(self, direction: int) -> None:
        """Left/Right: one frame; Ctrl: the previous/next key; Shift: move the key here a frame."""
        if self._ctrl():
            self.timeline.next_key(direction)
        elif self._shift():
            self.timeline.shift_key(direction)
        else:
            self.timeline.step(direction)

    def _copy_key(self) -> None:
        if self._ctrl():
            self.timeline.copy_key()

    def _paste_key(self) -> None:
        if self._ctrl():
            self.timeline.paste_key()

    def _undo_key(self) -> None:
        if self._ctrl():
            shift = dpg.is_key_down(dpg.mvKey_LShift) or dpg.is_key_down(dpg.mvKey_RShift)
            self.redo() if shift else self.undo()

    def weights_tool(self, tool: str) -> None:
        """Weights > Smooth / Limit to 4 / Normalize: one undo step each."""
        self.guarded("Cannot change the weights", lambda: self.state.weights_tool(tool))
        self.sync_widgets()

    def pose_tool(self, tool: str) -> None:
        """Pose > Mirror pose ("mirror") / Copy left or right side ("left", "right")."""
        self.guarded("Cannot change the pose", lambda: self.state.mirror() if tool == "mirror"
                     else self.state.copy_side(tool))
        self.after_timeline_edit()

    def undo(self) -> None:
        label = self.state.undo()
        if label is not None:
            self.after_timeline_edit()

    def redo(self) -> None:
        label = self.state.redo()
        if label is not None:
            self.after_timeline_edit()

    # -- actions (menus, toolbar, keys) -----------------------------------------------------
    def select(self, joint: Optional[int]) -> None:
        self.panel.select(joint)

    def scroll_to_joint(self, joint: int) -> None:
        """Scroll the joint panel so the joint's node is near the top (once it is laid out)."""
        self.panel.scroll_to_joint(joint)

    def reset_pose(self) -> None:
        self.state.reset_pose()
        self.sync_widgets()

    def fit(self) -> None:
        self.state.fit()

    def front_view(self) -> None:
        cam = self.state.camera
        cam.yaw, cam.pitch = 0.0, 0.0
        self.state.fit()

    def quit(self) -> None:
        self.quit_requested = True

    def open_model(self, path: str) -> bool:
        """Open a model file; on failure show the error dialog and keep the current model."""
        ok = self.guarded("Cannot open the model", lambda: self.state.open_model(path))
        self._after_model_change()
        return ok

    def switch_model(self, entry: ModelEntry) -> bool:
        """Make a library entry current; on failure show the error dialog and keep the model."""
        ok = self.guarded("Cannot open the model", lambda: self.state.switch_to(entry))
        self._after_model_change()
        return ok

    def _after_model_change(self) -> None:
        self.panel.build()
        self.parts_panel.build()
        self.shape_keys.build()
        self.sync_widgets()
        self.library_window.refresh()   # the library is the current model's

    def guarded(self, title: str, action: Callable[[], object]) -> bool:
        """Run ``action``; show an error dialog for the expected failures."""
        try:
            action()
        except (pyskin.ParseError, OSError, ValueError, IndexError) as e:
            self.show_error(title, str(e))
            return False
        return True

    def show_error(self, title: str, message: str) -> None:
        self.menus.show_error(title, message)

    # -- input ------------------------------------------------------------------------------
    def _on_wheel(self, sender, delta, user_data) -> None:
        if dpg.is_item_hovered("image"):
            self.state.zoom(ZOOM_PER_NOTCH ** float(delta))

    def _poll_mouse(self) -> None:
        mouse = tuple(dpg.get_mouse_pos(local=False))
        buttons = (dpg.mvMouseButton_Left, dpg.mvMouseButton_Right, dpg.mvMouseButton_Middle)
        if self._drag is None:
            for b in buttons:
                if dpg.is_mouse_button_down(b) and dpg.is_item_hovered("image"):
                    self._drag = (b, mouse, self._ik_press(b, mouse))
                    break
            return
        button, last, kind = self._drag
        if not dpg.is_mouse_button_down(button):
            self._drag = None
            if kind == IK_DRAG:
                self.state.end_ik()
                self.panel.sync()   # the chain's joints show their new angles in the tree
            return
        dx, dy = mouse[0] - last[0], mouse[1] - last[1]
        self._drag = (button, mouse, kind)
        if (dx == 0 and dy == 0) or kind == PIN_PRESS:
            return
        if kind == IK_DRAG:
            x, y = self._view_pixel(mouse)
            if self.state.drag_ik(x, y, self.viewport.width, self.viewport.height):
                self.panel.follow_pose()
                self.timeline.sync()
        elif button == dpg.mvMouseButton_Left:
            self.state.orbit(-dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL)
        else:
            self.state.pan(dx / self.viewport.height, dy / self.viewport.height)

    def _view_pixel(self, mouse: Tuple[float, float]) -> Tuple[float, float]:
        """Window mouse coordinates as pixel coordinates of the 3D view's picture."""
        x0, y0 = self.image_rect()
        return mouse[0] - x0, mouse[1] - y0

    def _ik_press(self, button: int, mouse: Tuple[float, float]) -> str:
        """What a press in the view starts: in IK mode (the toolbar's IK drag, or Alt held) a
        left press on a joint drags it (IK_DRAG) and a right press pins or unpins it
        (PIN_PRESS); anything else moves the camera (VIEW_DRAG)."""
        alt = dpg.is_key_down(dpg.mvKey_LAlt) or dpg.is_key_down(dpg.mvKey_RAlt)
        if not (self.state.ik_mode or alt) or button == dpg.mvMouseButton_Middle:
            return VIEW_DRAG
        x, y = self._view_pixel(mouse)
        joint = self.state.pick_joint(x, y, self.viewport.width, self.viewport.height)
        if joint is None:
            return VIEW_DRAG
        if button == dpg.mvMouseButton_Left:
            self.state.begin_ik(joint)
            self.panel.select(joint)
            return IK_DRAG
        self.state.toggle_pin(joint)
        return PIN_PRESS

    # -- per frame --------------------------------------------------------------------------
    def _view_size_wanted(self) -> Optional[Tuple[int, int]]:
        """The 3D view's size as the last frame laid it out (None before the first frame)."""
        w, h = dpg.get_item_rect_size("view")
        if w < 2 or h < 2:
            return None
        return max(MIN_SIZE, int(w)), max(MIN_SIZE, int(h))

    def _sync_size(self) -> None:
        wanted = self._view_size_wanted()
        if wanted is None:
            return
        if self.viewport.resize(*wanted):
            self._new_texture()
            dpg.configure_item("image", width=self.viewport.width, height=self.viewport.height)

    def _new_texture(self) -> None:
        """A raw texture of the picture's size on the viewport's buffer, in place of the old one
        (one raw texture at a time: Dear PyGui uploads every raw texture every frame)."""
        old = self._texture
        self._texture_size = self.viewport.texture_size
        self._texture = dpg.add_raw_texture(*self._texture_size, self.viewport.texture,
                                            format=dpg.mvFormat_Float_rgba, parent="textures")
        self._bound = self.viewport.texture
        dpg.configure_item("image", texture_tag=self._texture)   # drawn at the view's size: stretched
        dpg.delete_item(old)

    def _show_picture(self) -> None:
        """Point the view at the viewport's new picture: a pointer swap at the same size, a new
        texture when it switched between coarse and full size (at most twice per drag)."""
        if self.viewport.texture_size != self._texture_size:
            self._new_texture()
        elif self.viewport.texture is not self._bound:   # the worker's buffer took over: repoint, no copy
            dpg.set_value(self._texture, self.viewport.texture)
            self._bound = self.viewport.texture

    def _idle_wait(self, rendered: bool) -> None:
        now = time.perf_counter()
        mouse = tuple(dpg.get_mouse_pos(local=False))
        busy = rendered or mouse != self._last_mouse or self._drag is not None or any(
            dpg.is_mouse_button_down(b) for b in (dpg.mvMouseButton_Left, dpg.mvMouseButton_Right))
        self._last_mouse = mouse
        if busy:
            self._last_activity = now
        elif self.throttle_when_idle and now - self._last_activity > IDLE_AFTER_S:
            time.sleep(IDLE_SLEEP_S)

    def _update_status(self) -> None:
        s, m, t = self.state, self.state.model, self.viewport.times
        fps = 1000.0 / self.frame_ms if self.frame_ms > 0 else 0.0
        clip = "" if s.clip is None else f"{s.clip.name} {s.clip_time:.2f} s{' (playing)' if s.playing else ''}   |   "
        # A colour mode's key takes the place of the frame-time details (it must not cover the
        # picture: the view shows exactly what was drawn).
        legend = s.color_legend() if s.display.shows_mesh else ""
        detail = (f"colours: {legend}" if legend else
                  f"skin {t.skin:.1f} ms   raster {t.raster:.1f} ms   upload+gui {self.gui_ms:.1f} ms")
        text = (f"{s.entry.name}   V {m.num_vertices}  F {m.num_faces}  J {m.num_joints}   |   {clip}{detail}   "
                f"|   {fps:.0f} fps   |   {self.viewport.width}x{self.viewport.height}"
                f"{f' (1/{t.divisor} while moving)' if t.divisor > 1 else ''}   "
                f"{s.method.value.upper()}")
        if s.selected_joint is not None:
            text += f"   |   selected: {joint_label(s.selected_joint, s.joint_names).replace('  ', ' ')}"
        if s.pins:
            text += f"   |   pinned: {', '.join(str(j) for j in sorted(s.pins))}"
        if text != self._status_text:
            dpg.set_value("status", text)
            self._status_text = text

    def frame(self) -> None:
        """One iteration of the main loop."""
        dpg.run_callbacks(dpg.get_callback_queue())
        self._poll_mouse()
        self.timeline.poll()   # a key marker dragged
        playing = self.state.playing
        if self.state.tick():   # a playing clip, posed where the wall clock says
            self.timeline.sync_time()
            self.panel.follow_pose()
            self.shape_keys.follow()
        if playing != self.state.playing:   # a clip without loop reached its end
            self.timeline.sync()
        if not dpg.is_mouse_button_down(dpg.mvMouseButton_Left):
            self.state.end_edit()   # a slider drag is over: the next change is a new undo step
        self._sync_size()
        self.panel.apply_scroll()
        rendered = self.viewport.render_async() if self.async_render else self.viewport.render(full=False)
        self._show_picture()
        self.export_dialog.poll()
        self.weights_dialog.poll()
        self._idle_wait(rendered)   # an export runs on while the idle window sleeps: more CPU for it
        self._update_status()   # before the frame draws it, so it tells of the picture on screen
        t0 = time.perf_counter()
        dpg.render_dearpygui_frame()
        t1 = time.perf_counter()
        gui = 1e3 * (t1 - t0)
        wall = 1e3 * (t1 - self._last_frame)
        self._last_frame = t1
        self.gui_ms = gui if self.gui_ms == 0 else 0.9 * self.gui_ms + 0.1 * gui
        self.frame_ms = wall if self.frame_ms == 0 else 0.9 * self.frame_ms + 0.1 * wall
        self.frames += 1

    def run(self, frames: Optional[int] = None, screenshot: Optional[str] = None) -> int:
        """The main loop: until the window closes, Quit, or ``frames`` frames; then save the
        window to ``screenshot`` (see capture). Returns the exit code."""
        count = 0
        while dpg.is_dearpygui_running() and not self.quit_requested:
            if frames is not None and count >= frames:
                break
            self.frame()
            count += 1
        if screenshot:
            self.capture(screenshot)
        return 0

    # -- waiting for states -----------------------------------------------------------------
    def run_until(self, condition: Callable[[], bool], what: str, limit: int = SETTLE_FRAME_LIMIT) -> int:
        """Run frames until ``condition()`` holds (checked before each); returns how many ran.

        Raises NotSettledError naming ``what`` if it still does not hold after ``limit`` frames.
        """
        for n in range(limit + 1):
            if condition():
                return n
            if n < limit:
                self.frame()
        raise NotSettledError(f"gave up after {limit} frames waiting for {what}")

    def layout_settled(self) -> bool:
        """The last frame laid the window out at the viewport's size, and the 3D view's picture
        and texture have the size of the view it sits in."""
        if self.frames == 0:
            return False
        client = (dpg.get_viewport_client_width(), dpg.get_viewport_client_height())
        main = tuple(int(v) for v in dpg.get_item_rect_size("main"))
        size = (self.viewport.width, self.viewport.height)
        image = tuple(int(v) for v in dpg.get_item_rect_size("image"))
        return main == client and self._view_size_wanted() == size and image == size

    def image_rect(self) -> Tuple[int, int]:
        """Top-left corner of the 3D view in window pixels."""
        x, y = dpg.get_item_rect_min("image")
        return int(x), int(y)

    def capture(self, path: Optional[str] = None, limit: int = SETTLE_FRAME_LIMIT) -> np.ndarray:
        """The window as (H, W, 3) uint8 RGB once it shows the current state; also saved to
        ``path`` (PNG) when given.

        It runs frames until the layout is settled and then grabs the window every frame
        until the 3D view on screen is exactly the picture of the current state, or, while
        the error dialog is open, until the dimmed view has stopped changing (the dialog's
        fade-in is over). NotSettledError after ``limit`` frames of either wait. The pictures
        are full size meanwhile (no coarse ones while a clip plays).
        """
        adaptive, self.viewport.adaptive = self.viewport.adaptive, False
        try:
            return self._capture(path, limit)
        finally:
            self.viewport.adaptive = adaptive

    def _capture(self, path: Optional[str], limit: int) -> np.ndarray:
        self.run_until(self.layout_settled, "the window layout to settle", limit)
        self.viewport.render()  # the picture of the current state at full size, not one frame behind
        self._show_picture()
        grabs: List[_Grab] = []
        expected: Optional[Tuple[int, np.ndarray]] = None
        for _ in range(limit + 1):   # one grab is delivered per frame, a frame after it is taken
            if grabs:
                if expected is None or expected[0] != self.viewport.frames_rendered:
                    expected = (self.viewport.frames_rendered, self.viewport.image()[..., :3])
                if self._screen_current(grabs, expected[1]):
                    break
            self._request_grab(grabs)
            self.frame()
        else:
            what = ("the dimmed view to stop changing behind the error dialog" if grabs and grabs[-1].modal
                    else "the 3D view on screen to show the current picture")
            raise NotSettledError(f"gave up after {limit} frames waiting for {what}")
        pixels = grabs[-1].pixels
        if path:
            from PIL import Image
            Image.fromarray(pixels, "RGB").save(str(path))
        return pixels

    def _request_grab(self, into: List[_Grab]) -> None:
        """Ask Dear PyGui for the framebuffer at the end of the next frame; it is appended to
        ``into`` when the frame after that runs the callbacks."""
        modal = bool(dpg.is_item_shown(ERROR_DIALOG) and dpg.is_item_visible(ERROR_DIALOG))

        def taken(sender, buffer, user_data) -> None:
            rgba = np.frombuffer(buffer, np.float32).reshape(buffer.get_height(), buffer.get_width(), 4)
            into.append(_Grab(np.rint(rgba[..., :3] * 255.0).astype(np.uint8), modal))
            del into[:-STILL_GRABS]   # only the last few are ever compared
        dpg.output_frame_buffer(callback=taken)

    def _view_region(self, pixels: np.ndarray) -> Tuple[np.ndarray, Tuple[int, int]]:
        """The part of a grab where the 3D view's picture is, and that part's size."""
        x0, y0 = self.image_rect()   # the image fills the view from its corner (no padding)
        vw, vh = (int(v) for v in dpg.get_item_rect_size("view"))
        x1 = min(x0 + min(self.viewport.width, vw), pixels.shape[1])
        y1 = min(y0 + min(self.viewport.height, vh), pixels.shape[0])
        return pixels[y0:y1, x0:x1], (max(0, y1 - y0), max(0, x1 - x0))

    def _screen_current(self, grabs: List[_Grab], picture: np.ndarray) -> bool:
        last = grabs[-1]
        region, (h, w) = self._view_region(last.pixels)
        if not dpg.is_item_shown(ERROR_DIALOG):
            return np.array_equal(region, picture[:h, :w])
        # The dialog dims everything behind it, fading in by frame time: wait until the dim
        # has begun (a grab can show the frame before it, even once the dialog reports itself
        # visible) and has stopped changing in grabs taken while the dialog was on screen.
        recent = grabs[-STILL_GRABS:]
        return (len(recent) == STILL_GRABS and not np.array_equal(region, picture[:h, :w])
                and all(g.modal and np.array_equal(self._view_region(g.pixels)[0], region) for g in recent))

    def shutdown(self) -> None:
        self.export_dialog.shutdown()
        self.weights_dialog.shutdown()
        self.viewport.close()
        dpg.destroy_context()
