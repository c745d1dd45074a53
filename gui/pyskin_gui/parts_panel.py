"""The Parts panel: one row per part of a whole scene (model.parts), with a checkbox that shows
or hides it in the 3D view (AppState.set_part_shown). Shown only when the model has more than
one part; built into the child window tagged ``parent``."""
from __future__ import annotations

from typing import Dict

import dearpygui.dearpygui as dpg

from .parts import part_rows
from .state import AppState
from .theme import SECTION_TITLE

__all__ = ["PartsPanel", "row_label", "ROW_HEIGHT", "MAX_HEIGHT"]

ROW_HEIGHT = 25    # pixels per checkbox row at the app's 15 px font (with item spacing)
MAX_HEIGHT = 190   # the panel scrolls beyond this


def row_label(row) -> str:
    """'Circle.001   3973 v   node 'Outer Base''."""
    return f"{row.name}   {row.vertices} v   {row.moved_by}"


class PartsPanel:
    def __init__(self, state: AppState, parent: str = "parts_panel") -> None:
        self.state = state
        self.parent = parent
        self._boxes: Dict[int, int] = {}   # part index -> checkbox

    @property
    def shown(self) -> bool:
        """The panel is on screen (the model has more than one part)."""
        return len(part_rows(self.state.model)) > 1

    def build(self) -> None:
        """(Re)build the rows for the current model; hide the panel for a one-part model."""
        dpg.delete_item(self.parent, children_only=True)
        self._boxes.clear()
        rows = part_rows(self.state.model)
        dpg.configure_item(self.parent, show=len(rows) > 1,
                           height=min(MAX_HEIGHT, 42 + ROW_HEIGHT * len(rows)))
        if len(rows) <= 1:
            return
        title = dpg.add_text(f"Parts ({len(rows)}; untick to hide)", parent=self.parent)
        dpg.bind_item_theme(title, SECTION_TITLE)
        hidden = self.state.hidden_parts
        for row in rows:
            self._boxes[row.index] = dpg.add_checkbox(label=row_label(row), parent=self.parent,
                                                      default_value=row.index not in hidden,
                                                      callback=self._on_box, user_data=row.index)

    def sync(self) -> None:
        hidden = self.state.hidden_parts
        for i, box in self._boxes.items():
            dpg.set_value(box, i not in hidden)

    def checkbox(self, index: int) -> int:
        """The checkbox item of part ``index`` (the GUI tests press it)."""
        return self._boxes[index]

    def _on_box(self, sender, value, index) -> None:
        self.state.set_part_shown(index, bool(value))
