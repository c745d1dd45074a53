"""The joint panel (root translation, the joint tree with its filter box and rotation sliders)
and the toolbar. The clip controls are the timeline's (timeline_panel).

Both are views of an AppState: their callbacks change the state, and ``sync()`` pushes the
state back into the widgets after a model switch, a pose load or a reset. Angles are degrees
in the widgets and radians in the state.
"""
from __future__ import annotations

import math
from typing import Callable, Dict, List, Optional, Tuple

import dearpygui.dearpygui as dpg
import numpy as np

from .parts import mesh_nodes, node_suffix
from .state import AppState, ColorMode, DisplayMode, Method, Shading, joint_label
from .theme import NORMAL_NODE, SECTION_TITLE, SELECTED_NODE

__all__ = ["JointPanel", "Toolbar", "ANGLE_LIMIT", "DISPLAY_LABELS", "METHOD_LABELS", "COLOR_LABELS",
           "SHADING_LABELS"]

ANGLE_LIMIT = 180.0          # slider range, degrees
AXES = "XYZ"

DISPLAY_LABELS = {DisplayMode.MESH: "Mesh", DisplayMode.SKELETON: "Skeleton", DisplayMode.BOTH: "Both",
                  DisplayMode.WIREFRAME: "Wireframe"}
METHOD_LABELS = {Method.LBS: "LBS", Method.DQS: "DQS"}
COLOR_LABELS = {ColorMode.SURFACE: "Surface", ColorMode.WEIGHTS: "Weights of selected joint",
                ColorMode.INFLUENCES: "Influence count", ColorMode.DISTORTION_LBS: "Distortion (LBS)",
                ColorMode.DISTORTION_DQS: "Distortion (DQS)", ColorMode.LBS_VS_DQS: "LBS vs DQS"}
SHADING_LABELS = {Shading.SMOOTH: "Smooth", Shading.FLAT: "Flat"}


def _inverse(labels: dict) -> dict:
    return {v: k for k, v in labels.items()}


class JointPanel:
    """The left panel, built into the child window tagged ``parent``.

    Every joint has its rows of sliders, but only the selected joint's are shown (unless all
    are asked for): Dear PyGui pays for each shown widget every frame, and the tree stays
    short enough to see at once.
    """

    def __init__(self, state: AppState, parent: str = "panel", after_edit: Callable[[], None] = lambda: None) -> None:
        """after_edit: called after a pose edit made here (the timeline shows it paused)."""
        self.state = state
        self.parent = parent
        self.after_edit = after_edit
        self.all_sliders = False   # slider rows for every joint, not just the selected one
        self._sliders: Dict[Tuple[int, int], Tuple[int, int]] = {}   # (joint, axis) -> (slider, input)
        self._root_sliders: List[int] = []
        self._nodes: Dict[int, int] = {}                               # tree node -> joint
        self._node_of: Dict[int, int] = {}                             # joint -> tree node
        self._rows_of: Dict[int, int] = {}                             # joint -> group of its slider rows
        self._scroll_to: Optional[int] = None   # joint whose tree node to scroll into view
        self._clicks: Optional[int] = None      # the tree nodes' click handler (made in build)
        self.filter_text = ""                   # the tree filter (kept while the model stays)
        self._built_for: Optional[object] = None   # the library entry the panel was built for
        self._carried: Dict[int, List[str]] = {}   # joint -> the meshes that follow it (parts.mesh_nodes)

    # -- building ---------------------------------------------------------------------------
    def build(self) -> None:
        """(Re)build the panel for the state's current model."""
        if self._clicks is None:
            with dpg.item_handler_registry() as self._clicks:
                dpg.add_item_clicked_handler(callback=self._on_node_clicked)
        dpg.delete_item(self.parent, children_only=True)
        self._sliders.clear()
        self._nodes.clear()
        self._node_of.clear()
        self._rows_of.clear()
        model = self.state.model
        if self.state.entry is not self._built_for:   # another model: its own names, no filter
            self._built_for, self.filter_text = self.state.entry, ""
        extent = float(model.extent()) if hasattr(model, "extent") else 1.0
        self._carried = mesh_nodes(model)   # a scene's extra nodes: the tree says which mesh they carry

        title = dpg.add_text("Root translation", parent=self.parent)
        dpg.bind_item_theme(title, SECTION_TITLE)
        self._root_sliders = []
        for axis in range(3):
            with dpg.group(horizontal=True, parent=self.parent):
                dpg.add_text(AXES[axis])
                s = dpg.add_slider_float(width=-64, min_value=-extent, max_value=extent, format="%.3f",
                                         callback=self._on_root, user_data=axis)
                dpg.add_button(label="0", width=40, callback=self._on_root_reset, user_data=(axis, s))
                self._root_sliders.append(s)
        dpg.add_separator(parent=self.parent)
        title = dpg.add_text("Joints (click to select; angles in degrees)", parent=self.parent)
        dpg.bind_item_theme(title, SECTION_TITLE)
        dpg.add_checkbox(label="Sliders for every joint", tag="all_sliders", parent=self.parent,
                         default_value=self.all_sliders, callback=self._on_all_sliders)
        hint = dpg.add_text("Click a joint's name to open its rotation sliders.", tag="slider_hint",
                            parent=self.parent, show=self._hint_shown())
        dpg.bind_item_theme(hint, SECTION_TITLE)
        dpg.add_input_text(tag="joint_filter", parent=self.parent, width=-1, hint="filter joints by name",
                           default_value=self.filter_text, callback=self._on_filter)

        for j, p in enumerate(model.parents):
            parent = self.parent if p < 0 else self._node_of[int(p)]
            node = dpg.add_tree_node(label=self._label(j), parent=parent, default_open=True, selectable=True)
            dpg.bind_item_handler_registry(node, self._clicks)
            self._nodes[node] = j
            self._node_of[j] = node
            dpg.bind_item_theme(node, NORMAL_NODE)
            rows = dpg.add_group(parent=node, show=self._rows_shown(j))
            dpg.bind_item_theme(rows, NORMAL_NODE)
            self._rows_of[j] = rows
            for axis in range(3):
                with dpg.group(horizontal=True, parent=rows):
                    dpg.add_text(AXES[axis])
                    slider = dpg.add_slider_float(width=-128, min_value=-ANGLE_LIMIT, max_value=ANGLE_LIMIT,
                                                  format="%.1f°", callback=self._on_angle_slider,
                                                  user_data=(j, axis))
                    box = dpg.add_input_float(width=62, step=0, format="%.1f", on_enter=True,
                                              callback=self._on_angle_input, user_data=(j, axis))
                    if axis == 0:
                        dpg.add_button(label="Reset", width=48, callback=self._on_reset_button, user_data=j)
                self._sliders[(j, axis)] = (slider, box)
        self.apply_filter()

    def typing(self) -> bool:
        """One of the open angle boxes is being typed in."""
        return any(dpg.is_item_active(box) for j in self._rows_of if self._rows_shown(j)
                   for _, box in (self._sliders[(j, axis)] for axis in range(3)))

    def follow_pose(self) -> None:
        """Per played frame: the open slider rows show the pose the clip put the model in."""
        shown = [j for j in self._rows_of if self._rows_shown(j)]
        if not shown:
            return
        rot = np.degrees(self.state.displayed_angles())
        for j in shown:
            for axis in range(3):
                slider, box = self._sliders[(j, axis)]
                if not dpg.is_item_active(slider):
                    dpg.set_value(slider, float(rot[j, axis]))
                    dpg.set_value(box, float(rot[j, axis]))

    def set_filter(self, text: str) -> None:
        """Show only the joints whose label holds ``text`` and their ancestors."""
        self.filter_text = str(text)
        if dpg.does_item_exist("joint_filter"):
            dpg.set_value("joint_filter", self.filter_text)
        self.apply_filter()

    def apply_filter(self) -> None:
        shown = set(self.state.filtered_joints(self.filter_text))
        for j, node in self._node_of.items():
            dpg.configure_item(node, show=j in shown)

    def tree_shown(self) -> List[int]:
        """The joints whose tree node is shown (it and all its ancestors), in joint order."""
        parents = self.state.model.parents
        shown: List[int] = []
        visible: Dict[int, bool] = {}
        for j in sorted(self._node_of):
            p = int(parents[j])
            visible[j] = bool(dpg.is_item_shown(self._node_of[j])) and (p < 0 or visible.get(p, False))
            if visible[j]:
                shown.append(j)
        return shown

    def sync(self) -> None:
        """Push the state into every widget of the panel."""
        state = self.state
        rot = np.degrees(state.displayed_angles())
        for (j, axis), (slider, box) in self._sliders.items():
            dpg.set_value(slider, float(rot[j, axis]))
            dpg.set_value(box, float(rot[j, axis]))
        root = state.root_translation
        for axis, s in enumerate(self._root_sliders):
            dpg.set_value(s, float(root[axis]))
        for node, j in self._nodes.items():
            dpg.bind_item_theme(node, SELECTED_NODE if j == state.selected_joint else NORMAL_NODE)
            dpg.configure_item(node, label=self._label(j, rot[j]))
        self._show_rows()

    # -- what the panel shows (also what the GUI tests look at) ------------------------------
    def angle_widgets(self, joint: int, axis: int) -> Tuple[int, int]:
        """The (slider, input box) items of one joint's angle about axis 0, 1 or 2."""
        return self._sliders[(joint, axis)]

    def node(self, joint: int) -> int:
        """The joint's tree node item."""
        return self._node_of[joint]

    def joints(self) -> List[int]:
        """The joints the panel has a tree node and angle sliders for, in joint order."""
        return sorted(j for j in self._node_of if all((j, axis) in self._sliders for axis in range(3)))

    def rows_shown(self) -> List[int]:
        """The joints whose slider rows are shown, in joint order."""
        return sorted(j for j, rows in self._rows_of.items() if dpg.is_item_shown(rows))

    def _label(self, joint: int, degrees: Optional[np.ndarray] = None) -> str:
        """The joint's name, and its angles once it is posed, so the tree shows the whole pose
        with only the selected joint's sliders open. The selected joint's label leaves them
        out: its sliders show them, and relabelling a tree node on every slider step would
        cost Dear PyGui a millisecond or two a frame."""
        suffix = node_suffix(self.state.model, joint, self._carried)
        if joint == self.state.selected_joint:
            return joint_label(joint, self.state.joint_names) + suffix
        if degrees is None:
            degrees = np.degrees(self.state.displayed_angles()[joint])
        return joint_label(joint, self.state.joint_names, degrees) + suffix

    def _refresh_label(self, joint: int) -> None:
        if joint in self._node_of:
            dpg.configure_item(self._node_of[joint], label=self._label(joint))

    def _rows_shown(self, joint: int) -> bool:
        return self.all_sliders or joint == self.state.selected_joint

    def _hint_shown(self) -> bool:
        return not self.all_sliders and self.state.selected_joint is None

    def _show_rows(self) -> None:
        for j, rows in self._rows_of.items():
            dpg.configure_item(rows, show=self._rows_shown(j))
        dpg.configure_item("slider_hint", show=self._hint_shown())

    # -- selection and scrolling ------------------------------------------------------------
    def select(self, joint: Optional[int]) -> None:
        """Select a joint (None: none): the state, the tree's colours, its open rows and labels."""
        previous = self.state.selected_joint
        self.state.select(joint)
        if previous != joint:
            if previous is not None and previous in self._node_of:
                dpg.bind_item_theme(self._node_of[previous], NORMAL_NODE)
            if joint is not None:
                dpg.bind_item_theme(self._node_of[joint], SELECTED_NODE)
            for j in (previous, joint):
                if j is not None and j in self._rows_of:
                    dpg.configure_item(self._rows_of[j], show=self._rows_shown(j))
                    self._refresh_label(j)
            dpg.configure_item("slider_hint", show=self._hint_shown())

    def set_all_sliders(self, on: bool) -> None:
        """Show every joint's slider rows (True) or only the selected joint's (False)."""
        self.all_sliders = bool(on)
        dpg.set_value("all_sliders", self.all_sliders)
        self._show_rows()

    def scroll_to_joint(self, joint: int) -> None:
        """Scroll the panel so the joint's node is near the top, once the tree is laid out."""
        self._scroll_to = joint

    def apply_scroll(self) -> None:
        """Per frame: do a scroll asked for by scroll_to_joint once the items have rects."""
        if self._scroll_to is None:
            return
        node = self._node_of.get(self._scroll_to)
        if node is None:
            self._scroll_to = None
            return
        first = dpg.get_item_children(self.parent, 1)[0]
        if dpg.get_item_rect_size(first)[1] <= 0 or dpg.get_item_rect_size(node)[1] <= 0:
            return   # not laid out yet (rects are known after the frame that draws the items)
        self._scroll_to = None
        # Both rects move with the scroll, so their difference is the node's content offset.
        offset = dpg.get_item_rect_min(node)[1] - dpg.get_item_rect_min(first)[1]
        dpg.set_y_scroll(self.parent, max(0.0, float(offset) - 250.0))

    # -- pose edits -------------------------------------------------------------------------
    def reset_joint(self, joint: Optional[int]) -> None:
        """Zero one joint's rotation (None: the selected joint, if any) and select it."""
        j = self.state.selected_joint if joint is None else joint
        if j is None:
            return
        self.state.reset_joint(j)
        for axis in range(3):
            for item in self._sliders[(j, axis)]:
                dpg.set_value(item, 0.0)
        self._refresh_label(j)
        self.select(j)
        self.after_edit()

    # -- callbacks (sender, app_data, user_data) --------------------------------------------
    def _on_angle_slider(self, sender, degrees, user_data) -> None:
        j, axis = user_data
        self.state.set_angle(j, axis, math.radians(float(degrees)))   # pauses a playing clip
        dpg.set_value(self._sliders[(j, axis)][1], float(degrees))
        self.select(j)
        self.after_edit()

    def _on_angle_input(self, sender, degrees, user_data) -> None:
        j, axis = user_data
        degrees = float(degrees)
        if not math.isfinite(degrees):
            return
        self.state.set_angle(j, axis, math.radians(degrees))
        dpg.set_value(self._sliders[(j, axis)][0], max(-ANGLE_LIMIT, min(ANGLE_LIMIT, degrees)))
        self.select(j)
        self.after_edit()

    def _on_reset_button(self, sender, app_data, joint) -> None:
        self.reset_joint(joint)

    def _on_root(self, sender, value, axis) -> None:
        self.state.set_root_translation(axis, float(value))
        self.after_edit()

    def _on_root_reset(self, sender, app_data, user_data) -> None:
        axis, slider = user_data
        dpg.set_value(slider, 0.0)
        self.state.set_root_translation(axis, 0.0)

    def _on_filter(self, sender, text, user_data) -> None:
        self.set_filter(text)

    def _on_all_sliders(self, sender, value, user_data) -> None:
        self.set_all_sliders(value)

    def _on_node_clicked(self, sender, app_data, user_data) -> None:
        node = app_data[1]
        if node in self._nodes:
            self.select(self._nodes[node])


class Toolbar:
    """The row under the menus: what to show, the skinning method, the colouring and shading,
    Fit and Reset pose."""

    def __init__(self, state: AppState, fit: Callable[[], None], reset_pose: Callable[[], None]) -> None:
        self.state = state
        self._fit = fit
        self._reset_pose = reset_pose

    def build(self) -> None:
        """Add the toolbar at the current position of the container stack."""
        with dpg.group(horizontal=True):
            dpg.add_text("Show")
            dpg.add_radio_button(list(DISPLAY_LABELS.values()), tag="display", horizontal=True,
                                 callback=self._on_display)
            dpg.add_spacer(width=10)
            dpg.add_text("Skinning")
            dpg.add_radio_button(list(METHOD_LABELS.values()), tag="method", horizontal=True, callback=self._on_method)
            dpg.add_spacer(width=10)
            dpg.add_text("Colour")
            dpg.add_combo(list(COLOR_LABELS.values()), tag="color_mode", width=200, callback=self._on_color_mode)
            dpg.add_combo(list(SHADING_LABELS.values()), tag="shading", width=80, callback=self._on_shading)
            dpg.add_spacer(width=10)
            dpg.add_button(label="Fit (F)", callback=lambda: self._fit())
            dpg.add_button(label="Reset pose", callback=lambda: self._reset_pose())
            dpg.add_spacer(width=10)
            dpg.add_checkbox(label="IK drag", tag="ik_mode", callback=lambda s, v: setattr(self.state, "ik_mode", v))

    def sync(self) -> None:
        state = self.state
        dpg.set_value("display", DISPLAY_LABELS[state.display])
        dpg.set_value("method", METHOD_LABELS[state.method])
        dpg.set_value("color_mode", COLOR_LABELS[state.color_mode])
        dpg.set_value("shading", SHADING_LABELS[state.shading])
        dpg.set_value("ik_mode", state.ik_mode)

    def _on_display(self, sender, label, user_data) -> None:
        self.state.set_display(_inverse(DISPLAY_LABELS)[label])

    def _on_method(self, sender, label, user_data) -> None:
        self.state.set_method(_inverse(METHOD_LABELS)[label])

    def _on_color_mode(self, sender, label, user_data) -> None:
        self.state.set_color_mode(_inverse(COLOR_LABELS)[label])

    def _on_shading(self, sender, label, user_data) -> None:
        self.state.set_shading(_inverse(SHADING_LABELS)[label])
