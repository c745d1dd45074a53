"""The Shape keys panel: one slider (0..1) per morph target of the model, labelled with its
name (model.morph_names). A drag sets the weight through AppState.set_morph_weight (one undo
step, pausing a playing clip); ``follow()`` puts the sliders where a playing or scrubbed clip
put the weights. The timeline's Key pose (K) keys them with the joints. Shown only for a model
with morph targets; built into the child window tagged ``parent``."""
from __future__ import annotations

from typing import Callable, List

import dearpygui.dearpygui as dpg

from .state import AppState
from .theme import SECTION_TITLE

__all__ = ["ShapeKeysPanel", "ROW_HEIGHT", "MAX_HEIGHT"]

ROW_HEIGHT = 25
MAX_HEIGHT = 190


class ShapeKeysPanel:
    def __init__(self, state: AppState, after_edit: Callable[[], None] = lambda: None,
                 parent: str = "shape_keys_panel") -> None:
        """after_edit: called after a weight set here (the timeline shows the pause)."""
        self.state = state
        self.parent = parent
        self.after_edit = after_edit
        self._sliders: List[int] = []

    def build(self) -> None:
        """(Re)build the sliders for the current model; hide the panel without morph targets."""
        dpg.delete_item(self.parent, children_only=True)
        model = self.state.model
        k = model.num_morph_targets
        dpg.configure_item(self.parent, show=k > 0, height=min(MAX_HEIGHT, 42 + ROW_HEIGHT * k))
        self._sliders = []
        if not k:
            return
        title = dpg.add_text(f"Shape keys ({k}; K keys them with the pose)", parent=self.parent)
        dpg.bind_item_theme(title, SECTION_TITLE)
        weights = model.morph_weights
        for i, name in enumerate(model.morph_names):
            with dpg.group(horizontal=True, parent=self.parent):   # the name apart: the slider's rect is its bar
                self._sliders.append(dpg.add_slider_float(width=-150, min_value=0.0, max_value=1.0, format="%.3f",
                                                          default_value=float(weights[i]), callback=self._on_slider,
                                                          user_data=i))
                dpg.add_text(name)

    def slider(self, target: int) -> int:
        """The slider item of morph target ``target`` (the GUI tests drag it)."""
        return self._sliders[target]

    def sync(self) -> None:
        """Every slider shows the model's weight (after a model switch, an undo, a scrub)."""
        self.follow(force=True)

    def follow(self, force: bool = False) -> None:
        """Per played frame: the sliders show the weights the clip put the model in (a slider
        being dragged is left to the user unless ``force``)."""
        if not self._sliders:
            return
        weights = self.state.model.morph_weights
        if len(weights) != len(self._sliders):
            return
        for slider, w in zip(self._sliders, weights):
            if force or not dpg.is_item_active(slider):
                dpg.set_value(slider, float(w))

    def _on_slider(self, sender, value, target) -> None:
        self.state.set_morph_weight(target, float(value))
        self.after_edit()
