"""The command line both scenario scripts share: ``python SCENARIO.py OUT_DIR [app args...]``
builds the app with create_app(app args), runs ``scenario(app, out)`` and writes the report
it returns to OUT_DIR/report.json (the test reads it)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable, List

from pyskin_gui.app import create_app
from pyskin_gui.window import App


def run(scenario: Callable[[App, Path], dict], argv: List[str]) -> int:
    out = Path(argv[0])
    app = create_app(argv[1:])
    try:
        report = scenario(app, out)
    finally:
        app.shutdown()
    (out / "report.json").write_text(json.dumps(report, indent=1))
    return 0
