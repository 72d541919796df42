"""Repository invariants: cheap import, the public API, the README's commands."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_is_cheap():
    code = ("import sys, drakevia, drakevia.planning.pipeline, drakevia.cli\n"
            "heavy = [m for m in ('pydrake', 'matplotlib', 'scipy') if m in sys.modules]\n"
            "print(heavy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_public_api_resolves():
    import drakevia

    for name in drakevia.__all__:
        assert getattr(drakevia, name) is not None, name


def test_public_names_keep_their_type_on_repeated_access():
    """In a fresh interpreter: every name in __all__ is the same object on first and later access,
    also after its defining module (e.g. drakevia.sim.run for simulate) has been imported."""
    code = ("import drakevia, importlib, inspect\n"
            "first = {n: getattr(drakevia, n) for n in drakevia.__all__}\n"
            "for m in ('drakevia.sim.run', 'drakevia.planning.pipeline', 'drakevia.model.loading'):\n"
            "    importlib.import_module(m)\n"
            "bad = [n for n in drakevia.__all__ if getattr(drakevia, n) is not first[n]]\n"
            "mods = [n for n in drakevia.__all__ if inspect.ismodule(getattr(drakevia, n))]\n"
            "print(bad, mods, callable(drakevia.simulate), callable(drakevia.plan))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]", "[]", "True", "True"]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    command = "(command -v chromium >/dev/null || (apt-get update && apt-get install -y chromium)) && python -m pip install -e '.[test]' && python -m pytest -q"
    assert command in readme
    assert command in (ROOT / ".ci" / "run").read_text()
    assert "drakevia table1 --out out" in readme


def test_a_wheel_carries_the_models():
    """pyproject's data-files list every model file, so a non-editable install finds them."""
    import tomllib

    data_files = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["data-files"]
    shipped = {p.relative_to(ROOT) for patterns in data_files.values() for g in patterns for p in ROOT.glob(g)}
    models = {p.relative_to(ROOT) for p in (ROOT / "models").rglob("*") if p.is_file()}
    assert models and models <= shipped, models - shipped
    for target, patterns in data_files.items():
        assert all(Path(target).name == Path(g).parent.name for g in patterns), (target, patterns)


def test_model_lookup_falls_back_to_the_installed_share(tmp_path, monkeypatch):
    import pytest

    from drakevia.errors import ModelError
    from drakevia.model import config as robot_config

    checkout, share = tmp_path / "checkout_models", tmp_path / "share_models"
    (share / "hoap3_urdf").mkdir(parents=True)
    (share / "hoap3_urdf" / "hoap3_robot.yaml").write_text("robot: {}\n")
    monkeypatch.setattr(robot_config, "_MODEL_DIRS", (checkout, share))
    assert robot_config.default_robot_config_path() == share / "hoap3_urdf" / "hoap3_robot.yaml"
    monkeypatch.setattr(robot_config, "_MODEL_DIRS", (checkout,))
    with pytest.raises(ModelError, match="checkout_models"):
        robot_config.default_robot_config_path()
