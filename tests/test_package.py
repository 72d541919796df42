"""Repository invariants: cheap import, the public API, the README's commands."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_is_cheap():
    code = ("import sys, drakevia, drakevia.planner, drakevia.cli\n"
            "heavy = [m for m in ('pydrake', 'matplotlib', 'scipy') if m in sys.modules]\n"
            "print(heavy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_public_api_resolves():
    import drakevia

    for name in drakevia.__all__:
        assert getattr(drakevia, name) is not None, name


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    command = "(command -v chromium >/dev/null || (apt-get update && apt-get install -y chromium)) && python -m pip install -e '.[test]' && python -m pytest -q"
    assert command in readme
    assert command in (ROOT / ".ci" / "run").read_text()
    assert "drakevia table1 --out out" in readme
