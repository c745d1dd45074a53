"""The timeline under the 3D view: play/pause, loop, speed, key navigation and editing, the
clip combo, the frame rate, the scene range (start and end seconds) and a time slider over the
range with the clip's keys marked under it.

A view of AppState (its ``timeline`` and key edits): callbacks change the state, ``sync()``
pushes the state into the widgets, ``sync_time()`` is the cheap per-played-frame update and
``poll()`` (every frame) drags key markers: press on a marker to go to its key, drag it to move
the key (snapped to frames; one undo step on release).
Shortcuts (handled by the window): Space play/pause, K key pose, Delete delete key, Left/Right
one frame, Ctrl+Left/Right previous/next key, Shift+Left/Right move the key at the current time
one frame, Ctrl+C / Ctrl+V copy the key at the current time / paste it at the current time,
Ctrl+Z undo, Ctrl+Shift+Z redo.
"""
from __future__ import annotations

import contextlib
from typing import Callable, List, Optional, Tuple

import dearpygui.dearpygui as dpg
import numpy as np

from .state import AppState
from .theme import SECTION_TITLE
from .timeline import SPEEDS

__all__ = ["TimelinePanel", "NO_CLIP", "TIMELINE_HEIGHT"]

NO_CLIP = "(no clip: the slider pose)"
TIMELINE_HEIGHT = 80
CLIP_WIDTH = 200   # the clip combo, left of the time slider
RANGE_WIDTH = 64   # each of the scene range's boxes
MARKER_HEIGHT = 12
MARKER_GRAB = 6    # pixels either side of a marker a press grabs it
MARKER_COLOR = (240, 190, 60, 255)
DRAGGED_COLOR = (255, 120, 60, 255)
CURRENT_COLOR = (120, 200, 255, 255)
SLIDER_GRAB = 10.0  # the time slider's grab width: its centre travels over the width less this


class TimelinePanel:
    """Built into the child window tagged ``parent``; ``after_edit`` runs after a key edit or a
    pose change the joint panel must show (the window passes its widget sync)."""

    def __init__(self, state: AppState, after_edit: Callable[[], None], parent: str = "timeline") -> None:
        self.state = state
        self.parent = parent
        self.after_edit = after_edit
        self._markers_key: Optional[Tuple] = None   # what the key markers were drawn for
        self._now_line: Optional[int] = None        # the current time's mark among them
        self._drag: Optional[Tuple[float, float]] = None   # (key time, where it is dragged) while a marker moves
        self._was_down = False
        self.copied_key: Optional[float] = None     # Copy key's time, pasted by Paste key

    def build(self) -> None:
        with dpg.group(horizontal=True, parent=self.parent):
            dpg.add_button(label="Play", tag="tl_play", width=56, callback=lambda *_: self.toggle_play())
            dpg.add_checkbox(label="Loop", tag="tl_loop", default_value=self.state.timeline.loop,
                             callback=lambda s, v: self.state.timeline.set_loop(v))
            dpg.add_combo([f"{s:g}x" for s in SPEEDS], tag="tl_speed", width=64, default_value="1x",
                          callback=self._on_speed)
            dpg.add_button(label="|<", tag="tl_start", width=28, callback=lambda *_: self.step_to_start())
            dpg.add_button(label="<K", tag="tl_prev_key", width=32, callback=lambda *_: self.next_key(-1))
            dpg.add_button(label="K>", tag="tl_next_key", width=32, callback=lambda *_: self.next_key(1))
            dpg.add_button(label="Key (K)", tag="tl_key", callback=lambda *_: self.key_pose())
            dpg.add_button(label="Delete", tag="tl_delete", callback=lambda *_: self.delete_key())
            dpg.add_button(label="<1f", tag="tl_shift_left", width=32, callback=lambda *_: self.shift_key(-1))
            dpg.add_button(label="1f>", tag="tl_shift_right", width=32, callback=lambda *_: self.shift_key(1))
            dpg.add_button(label="Copy", tag="tl_copy", callback=lambda *_: self.copy_key())
            dpg.add_button(label="Paste", tag="tl_paste", callback=lambda *_: self.paste_key())
            dpg.add_text("fps")
            dpg.add_input_int(tag="tl_fps", width=44, default_value=30, min_value=1, max_value=240, step=0,
                              min_clamped=True, max_clamped=True, on_enter=True, callback=self._on_fps)
            info = dpg.add_text("", tag="tl_info")
            dpg.bind_item_theme(info, SECTION_TITLE)
        with dpg.group(horizontal=True, parent=self.parent):
            dpg.add_combo([NO_CLIP], tag="tl_clip", width=CLIP_WIDTH, default_value=NO_CLIP, callback=self._on_clip)
            for tag in ("tl_range_start", "tl_range_end"):   # the scene range, seconds, either side of the slider
                if tag == "tl_range_end":
                    dpg.add_text("to")
                dpg.add_input_float(tag=tag, width=RANGE_WIDTH, step=0, format="%.2f s", on_enter=True,
                                    callback=self._on_range)
            with dpg.group():
                dpg.add_slider_float(tag="tl_time", width=-1, min_value=0.0, max_value=1.0, format="%.3f s",
                                     callback=self._on_time)
                dpg.add_drawlist(1, MARKER_HEIGHT, tag="tl_markers")
        self.sync()

    # -- actions (buttons and shortcuts) -----------------------------------------------------
    def toggle_play(self) -> None:
        self.state.toggle_play()
        self.sync()

    def step(self, frames: int) -> None:
        self.state.timeline.step(frames)
        self.after_edit()

    def step_to_start(self) -> None:
        self.state.pause()
        self.state.set_clip_time(self.state.timeline.range.start)
        self.after_edit()

    def next_key(self, direction: int) -> None:
        if self.state.timeline.next_key(direction):
            self.after_edit()

    def key_pose(self) -> None:
        self.state.key_pose()
        self.after_edit()

    def delete_key(self) -> None:
        if self.state.delete_key():
            self.after_edit()

    def shift_key(self, frames: int) -> None:
        """Move the key at the current time by ``frames`` frames (nothing when there is none)."""
        if self.state.timeline.key_near() is not None:
            self.state.shift_key(frames)
            self.after_edit()

    def copy_key(self) -> None:
        """Remember the key at the current time for Paste key."""
        self.copied_key = self.state.timeline.key_near()
        self.sync_time()

    def paste_key(self) -> None:
        """Key the copied key's pose at the current time."""
        if self.copied_key is not None and self.state.clip is not None:
            self.state.copy_key(self.copied_key, self.state.clip_time)
            self.after_edit()

    # -- keeping the widgets in sync ----------------------------------------------------------
    def clip_labels(self) -> List[str]:
        clips = self.state.clips
        return [NO_CLIP] + [f"{i}: {c.name or 'clip'}  ({c.start:g}..{c.end:g} s)" for i, c in enumerate(clips)]

    def sync(self) -> None:
        """Push the whole timeline state into the widgets."""
        state, timeline = self.state, self.state.timeline
        labels = self.clip_labels()
        dpg.configure_item("tl_clip", items=labels)
        clip = state.clip
        dpg.set_value("tl_clip", NO_CLIP if clip is None else labels[state.clip_index + 1])
        dpg.configure_item("tl_play", label="Pause" if state.playing else "Play")
        for tag in ("tl_prev_key", "tl_next_key", "tl_delete", "tl_shift_left", "tl_shift_right", "tl_copy",
                    "tl_paste"):
            dpg.configure_item(tag, enabled=clip is not None)
        dpg.set_value("tl_loop", timeline.loop)
        dpg.set_value("tl_speed", f"{timeline.speed:g}x")
        dpg.set_value("tl_fps", round(timeline.fps))
        r = timeline.range
        for tag, value in (("tl_range_start", r.start), ("tl_range_end", r.end)):
            if not dpg.is_item_active(tag):
                dpg.set_value(tag, value)
        dpg.configure_item("tl_time", min_value=r.start, max_value=r.end)
        self.sync_time()

    def sync_time(self) -> None:
        """Per frame: the time slider (unless dragged), the time/frame text and the markers."""
        state, timeline = self.state, self.state.timeline
        clip = state.clip
        if not dpg.is_item_active("tl_time"):
            dpg.set_value("tl_time", state.clip_time)
        frame = f"frame {timeline.frame} / {timeline.num_frames - 1}"
        if clip is None:
            text = f"{frame}   no clip (K keys one)"
        else:
            key = "  [key]" if timeline.key_near() is not None else ""
            copied = f"  copied {self.copied_key:.2f} s" if self.copied_key is not None else ""
            text = f"{frame}   {len(state.key_times())} keys{key}{copied}"
        if dpg.get_value("tl_info") != text:
            dpg.set_value("tl_info", text)
        self._draw_markers()

    def _draw_markers(self) -> None:
        """A tick under the time slider at each key, drawn again only when the keys or the
        slider's width change, and a mark at the current time, moved every frame."""
        state = self.state
        clip = state.clip
        width = int(dpg.get_item_rect_size("tl_time")[0])
        if width < 2:
            return
        keys = state.key_times()
        r = state.timeline.range
        what = (id(clip), width, keys.tobytes(), r, self._drag)
        x_of = self._x_of
        if what != self._markers_key:
            self._markers_key = what
            dpg.delete_item("tl_markers", children_only=True)
            dpg.configure_item("tl_markers", width=width, height=MARKER_HEIGHT)
            self._now_line = None
            if clip is None:
                return
            for t in keys:
                dragged = self._drag is not None and abs(float(t) - self._drag[0]) < 1e-9
                x = x_of(self._drag[1] if dragged else float(t))
                color = DRAGGED_COLOR if dragged else MARKER_COLOR
                dpg.draw_triangle((x, 0), (x - 5, MARKER_HEIGHT - 1), (x + 5, MARKER_HEIGHT - 1),
                                  color=color, fill=color, parent="tl_markers")
            self._now_line = dpg.draw_line((0, 0), (0, MARKER_HEIGHT), color=CURRENT_COLOR, thickness=2,
                                           parent="tl_markers")
        if self._now_line is not None:
            x = x_of(state.clip_time)
            dpg.configure_item(self._now_line, p1=(x, 0), p2=(x, MARKER_HEIGHT))

    # -- key markers: where they are, and dragging them ---------------------------------------
    def _width(self) -> float:
        return float(dpg.get_item_rect_size("tl_time")[0])

    def _x_of(self, t: float) -> float:
        """The drawlist x of time t: under the slider grab's centre when the slider is at t."""
        r, width = self.state.timeline.range, self._width()
        return SLIDER_GRAB / 2 + (t - r.start) / r.length * (width - SLIDER_GRAB)

    def _time_of(self, x: float) -> float:
        r, width = self.state.timeline.range, self._width()
        return r.start + (x - SLIDER_GRAB / 2) / max(width - SLIDER_GRAB, 1.0) * r.length

    def marker_pixel(self, t: float) -> Tuple[int, int]:
        """Window pixel of the marker of a key at time t (what a GUI test presses)."""
        x0, y0 = dpg.get_item_rect_min("tl_markers")
        return round(x0 + self._x_of(t)), int(y0 + MARKER_HEIGHT // 2)

    def poll(self) -> None:
        """Every frame: a left press on a key marker goes to its key; dragging moves the marker
        (snapped to the frame grid); the release moves the key there (one undo step)."""
        state = self.state
        down = dpg.is_mouse_button_down(dpg.mvMouseButton_Left)
        pressed, self._was_down = down and not self._was_down, down
        if self._drag is None:
            if not pressed or state.clip is None or not dpg.is_item_hovered("tl_markers"):
                return
            x = dpg.get_mouse_pos(local=False)[0] - dpg.get_item_rect_min("tl_markers")[0]
            keys = state.key_times()
            if not len(keys):
                return
            xs = np.array([self._x_of(float(t)) for t in keys])
            k = int(np.argmin(np.abs(xs - x)))
            if abs(xs[k] - x) > MARKER_GRAB:
                return
            t = float(keys[k])
            state.pause()
            state.set_clip_time(t)
            self._drag = (t, t)
            self.after_edit()
            return
        t_key, _ = self._drag
        x = dpg.get_mouse_pos(local=False)[0] - dpg.get_item_rect_min("tl_markers")[0]
        t = state.timeline.range.snap(self._time_of(x), state.timeline.fps)
        if down:
            if t != self._drag[1]:
                self._drag = (t_key, t)
                self._draw_markers()
            return
        self._drag = None
        if abs(t - t_key) > 1e-9:
            state.move_key(t_key, t)
        self.after_edit()

    def marker_positions(self) -> List[float]:
        """The key markers' x positions in the drawlist (what the GUI tests look at)."""
        out = []
        for item in dpg.get_item_children("tl_markers", 2) or []:
            if dpg.get_item_type(item).endswith("mvDrawTriangle"):
                out.append(float(dpg.get_item_configuration(item)["p1"][0]))
        return out

    # -- callbacks ----------------------------------------------------------------------------
    def _on_clip(self, sender, label, user_data) -> None:
        labels = self.clip_labels()
        index = labels.index(label) - 1 if label in labels else -1
        self.state.select_clip(None if index < 0 else index)
        self.after_edit()

    def _on_time(self, sender, seconds, user_data) -> None:
        self.state.set_clip_time(float(seconds))
        self.after_edit()

    def _on_range(self, sender, value, user_data) -> None:
        start, end = float(dpg.get_value("tl_range_start")), float(dpg.get_value("tl_range_end"))
        with contextlib.suppress(ValueError):   # an end before the start: the boxes show the range as it stays
            self.state.set_scene_range(start, end)
        self.after_edit()

    def _on_speed(self, sender, label, user_data) -> None:
        self.state.timeline.set_speed(float(label.rstrip("x")))

    def _on_fps(self, sender, fps, user_data) -> None:
        self.state.timeline.set_fps(float(fps))
        self.sync()
