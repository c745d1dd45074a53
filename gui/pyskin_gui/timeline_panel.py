"""The timeline under the 3D view: play/pause, loop, speed, key navigation and editing, the
clip combo, the frame rate, and a time slider with the clip's keys marked under it.

A view of AppState (its ``timeline`` and key edits): callbacks change the state, ``sync()``
pushes the state into the widgets, ``sync_time()`` is the cheap per-played-frame update.
Shortcuts (handled by the window): Space play/pause, K key pose, Delete delete key, Left/Right
one frame, Ctrl+Left/Right previous/next key, Ctrl+Z undo, Ctrl+Shift+Z redo.
"""
from __future__ import annotations

from typing import Callable, List, Optional, Tuple

import dearpygui.dearpygui as dpg

from .state import AppState
from .theme import SECTION_TITLE
from .timeline import SPEEDS

__all__ = ["TimelinePanel", "NO_CLIP", "TIMELINE_HEIGHT"]

NO_CLIP = "(no clip: the slider pose)"
TIMELINE_HEIGHT = 76
CLIP_WIDTH = 230   # the clip combo, left of the time slider
MARKER_HEIGHT = 9
MARKER_COLOR = (240, 190, 60, 255)
CURRENT_COLOR = (120, 200, 255, 255)


class TimelinePanel:
    """Built into the child window tagged ``parent``; ``after_edit`` runs after a key edit or a
    pose change the joint panel must show (the window passes its widget sync)."""

    def __init__(self, state: AppState, after_edit: Callable[[], None], parent: str = "timeline") -> None:
        self.state = state
        self.parent = parent
        self.after_edit = after_edit
        self._markers_key: Optional[Tuple] = None   # what the key markers were drawn for
        self._now_line: Optional[int] = None        # the current time's mark among them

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
            dpg.add_button(label="Key pose (K)", tag="tl_key", callback=lambda *_: self.key_pose())
            dpg.add_button(label="Delete key", tag="tl_delete", callback=lambda *_: self.delete_key())
            dpg.add_text("fps")
            dpg.add_input_int(tag="tl_fps", width=44, default_value=30, min_value=1, max_value=240, step=0,
                              min_clamped=True, max_clamped=True, on_enter=True, callback=self._on_fps)
            info = dpg.add_text("", tag="tl_info")
            dpg.bind_item_theme(info, SECTION_TITLE)
        with dpg.group(horizontal=True, parent=self.parent):
            dpg.add_combo([NO_CLIP], tag="tl_clip", width=CLIP_WIDTH, default_value=NO_CLIP, callback=self._on_clip)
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
        if self.state.clip is not None:
            self.state.pause()
            self.state.set_clip_time(self.state.clip.start)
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
        dpg.configure_item("tl_play", label="Pause" if state.playing else "Play", enabled=clip is not None)
        for tag in ("tl_start", "tl_prev_key", "tl_next_key", "tl_delete", "tl_time"):
            dpg.configure_item(tag, enabled=clip is not None)
        dpg.set_value("tl_loop", timeline.loop)
        dpg.set_value("tl_speed", f"{timeline.speed:g}x")
        dpg.set_value("tl_fps", round(timeline.fps))
        if clip is not None:
            dpg.configure_item("tl_time", min_value=clip.start, max_value=max(clip.end, clip.start + 1e-6))
        self.sync_time()

    def sync_time(self) -> None:
        """Per frame: the time slider (unless dragged), the time/frame text and the markers."""
        state, timeline = self.state, self.state.timeline
        clip = state.clip
        if clip is not None and not dpg.is_item_active("tl_time"):
            dpg.set_value("tl_time", state.clip_time)
        if clip is None:
            text = "no clip: K keys a new one"
        else:
            key = "  [key]" if timeline.key_near() is not None else ""
            text = f"frame {timeline.frame} / {timeline.num_frames - 1}   {len(state.key_times())} keys{key}"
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
        what = (id(clip), width, keys.tobytes())
        # The slider's grab travels over the width less its own size; keys sit at its centres.
        grab = 10.0
        span = max(clip.end - clip.start, 1e-9) if clip is not None else 1.0

        def x_of(t: float) -> float:
            return grab / 2 + (t - clip.start) / span * (width - grab)
        if what != self._markers_key:
            self._markers_key = what
            dpg.delete_item("tl_markers", children_only=True)
            dpg.configure_item("tl_markers", width=width, height=MARKER_HEIGHT)
            self._now_line = None
            if clip is None:
                return
            for t in keys:
                x = x_of(float(t))
                dpg.draw_triangle((x, 0), (x - 4, MARKER_HEIGHT - 1), (x + 4, MARKER_HEIGHT - 1),
                                  color=MARKER_COLOR, fill=MARKER_COLOR, parent="tl_markers")
            self._now_line = dpg.draw_line((0, 0), (0, MARKER_HEIGHT), color=CURRENT_COLOR, thickness=2,
                                           parent="tl_markers")
        if clip is not None and self._now_line is not None:
            x = x_of(state.clip_time)
            dpg.configure_item(self._now_line, p1=(x, 0), p2=(x, MARKER_HEIGHT))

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
        if self.state.clip is not None:
            self.state.set_clip_time(float(seconds))
            self.after_edit()

    def _on_speed(self, sender, label, user_data) -> None:
        self.state.timeline.set_speed(float(label.rstrip("x")))

    def _on_fps(self, sender, fps, user_data) -> None:
        self.state.timeline.set_fps(float(fps))
        self.sync()
