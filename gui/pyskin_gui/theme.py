"""The app's font and themes (Dear PyGui items, made once per context).

Themes cascade to children in Dear PyGui, so the joint panel binds one of ``SELECTED_NODE``
or ``NORMAL_NODE`` to every tree node and slider row explicitly.
"""
from __future__ import annotations

from pathlib import Path

import dearpygui.dearpygui as dpg

__all__ = ["build_fonts_and_themes", "APP_THEME", "NO_PADDING", "SELECTED_NODE", "NORMAL_NODE", "SECTION_TITLE"]

FONT_CANDIDATES = ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                   "/usr/share/fonts/TTF/DejaVuSans.ttf",
                   "/Library/Fonts/Arial.ttf", "C:/Windows/Fonts/segoeui.ttf")

APP_THEME = "app_theme"
NO_PADDING = "no_padding"          # the 3D view's child window
SELECTED_NODE = "selected_node"
NORMAL_NODE = "normal_node"
SECTION_TITLE = "section_title"


def build_fonts_and_themes() -> None:
    """Register the font (the first of FONT_CANDIDATES that exists) and the themes, and bind
    the app-wide ones. Call once, after ``dpg.create_context``."""
    font = next((f for f in FONT_CANDIDATES if Path(f).is_file()), None)
    if font:
        with dpg.font_registry():
            dpg.bind_font(dpg.add_font(font, 15))
    with dpg.theme(tag=APP_THEME), dpg.theme_component(dpg.mvAll):
        dpg.add_theme_style(dpg.mvStyleVar_FrameRounding, 3)
        dpg.add_theme_style(dpg.mvStyleVar_GrabRounding, 3)
        dpg.add_theme_style(dpg.mvStyleVar_WindowRounding, 4)
        dpg.add_theme_style(dpg.mvStyleVar_ItemSpacing, 6, 4)
        dpg.add_theme_style(dpg.mvStyleVar_IndentSpacing, 11)
        dpg.add_theme_color(dpg.mvThemeCol_WindowBg, (30, 32, 36))
        dpg.add_theme_color(dpg.mvThemeCol_ChildBg, (24, 26, 30))
        dpg.add_theme_color(dpg.mvThemeCol_FrameBg, (48, 52, 60))
        dpg.add_theme_color(dpg.mvThemeCol_SliderGrab, (110, 150, 220))
        dpg.add_theme_color(dpg.mvThemeCol_Header, (52, 70, 100))
    dpg.bind_theme(APP_THEME)
    with dpg.theme(tag=NO_PADDING), dpg.theme_component(dpg.mvAll):
        dpg.add_theme_style(dpg.mvStyleVar_WindowPadding, 0, 0)
        # No background under the picture: the image covers it, and filling it first
        # costs llvmpipe about 3 ms a frame.
        dpg.add_theme_color(dpg.mvThemeCol_ChildBg, (0, 0, 0, 0))
    with dpg.theme(tag=SELECTED_NODE), dpg.theme_component(dpg.mvAll):
        dpg.add_theme_color(dpg.mvThemeCol_Text, (255, 120, 100))
        dpg.add_theme_color(dpg.mvThemeCol_Header, (120, 60, 55))
    with dpg.theme(tag=NORMAL_NODE), dpg.theme_component(dpg.mvAll):
        dpg.add_theme_color(dpg.mvThemeCol_Text, (235, 235, 235))
        dpg.add_theme_color(dpg.mvThemeCol_Header, (52, 70, 100))
    with dpg.theme(tag=SECTION_TITLE), dpg.theme_component(dpg.mvAll):
        dpg.add_theme_color(dpg.mvThemeCol_Text, (150, 175, 215))
