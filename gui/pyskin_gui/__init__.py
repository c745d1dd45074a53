"""pyskin's posing app (Dear PyGui). ``pyskin-gui [MODEL]`` starts it; see docs/app.md.

Only ``pyskin_gui.app`` imports dearpygui; ``state`` and ``viewport`` are plain Python.
"""
__all__: list = []
