"""pyskin's posing app (Dear PyGui). ``pyskin-gui [MODEL]`` starts it; see docs/app.md.

``app`` is the entry point (``main``, ``create_app``); ``window`` is the App (frame loop,
captures), built from ``panels`` (joint panel, toolbar), ``menus`` (menu bar, dialogs) and
``theme``: these are the modules that import dearpygui. ``state`` and ``viewport`` are
plain Python, tested without a display.
"""
__all__: list = []
