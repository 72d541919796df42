"""Figures of a plan: the plotted data read back from the artists, limits at their values, PNG output."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from drakevia import InputError, SchemaError
from drakevia.viz.figures import (
    CM_PER_M,
    joints_figure,
    toe_path_figure,
    torques_figure,
    write_figures,
    zmp_figure,
)


def _lines(ax, prefix: str) -> dict:
    return {line.get_gid(): line for line in ax.get_lines() if (line.get_gid() or "").startswith(prefix)}


def _hlines(ax, prefix: str) -> dict[str, tuple[float, str]]:
    """{gid: (y, linestyle)} of the horizontal lines whose gid starts with prefix (axhline: y data [v, v])."""
    out = {}
    for gid, line in _lines(ax, prefix).items():
        y = np.asarray(line.get_ydata(), dtype=float)
        assert y.size == 2 and y[0] == y[1], gid
        out[gid] = (float(y[0]), line.get_linestyle())
    return out


def test_import_does_not_load_matplotlib():
    code = "import sys, drakevia.viz.figures; print([m for m in ('matplotlib', 'pydrake') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_toe_path_ball_and_foot_at_impact(ground):
    fig = toe_path_figure(ground)
    ax = fig.axes[0]
    toe = np.asarray(ground.samples["toe_position_m"])
    path = _lines(ax, "toe_path:")["toe_path:1-a"].get_xydata()
    np.testing.assert_array_equal(path, toe[:, [0, 2]] * CM_PER_M)
    ball = next(p for p in ax.patches if p.get_gid() == "ball")
    np.testing.assert_allclose(ball.center, np.array(ground.ball["centre_m"])[[0, 2]] * CM_PER_M, rtol=0, atol=1e-12)
    assert ball.radius == pytest.approx(ground.ball["radius_m"] * CM_PER_M)
    # The sole: a segment ending at the toe at impact, along the toe frame's x axis, as long as the foot box (108 mm).
    p = np.array(ground.impact["position_m"]) * CM_PER_M
    rot = np.array(ground.impact["rotation"])
    heel, front = _lines(ax, "sole_at_impact")["sole_at_impact"].get_xydata()
    np.testing.assert_allclose(front, p[[0, 2]], atol=1e-9)
    direction = (front - heel) / np.linalg.norm(front - heel)
    np.testing.assert_allclose(direction, rot[[0, 2], 0] / np.linalg.norm(rot[[0, 2], 0]), atol=1e-9)
    assert np.linalg.norm(front - heel) == pytest.approx(10.8, abs=1e-9)
    assert any(p.get_gid() == "foot_outline" for p in ax.patches)
    assert "1-a" in ax.get_title() and "(cm)" in ax.get_xlabel() and "(cm)" in ax.get_ylabel()


def test_replan_overlays_its_original(ground, half):
    ax = toe_path_figure(half, original=ground).axes[0]
    paths = _lines(ax, "toe_path:")
    assert set(paths) == {"toe_path:1-a'", "toe_path:1-a"}
    np.testing.assert_array_equal(paths["toe_path:1-a"].get_xydata(),
                                  np.asarray(ground.samples["toe_position_m"])[:, [0, 2]] * CM_PER_M)
    assert paths["toe_path:1-a"].get_linestyle() == "--"
    with pytest.raises(InputError, match="original = \"1-a'\" is invalid: expected the re-plan's source plan '1-a'"):
        toe_path_figure(half, original=half)


def test_zmp_and_its_two_kinds_of_limits(ground):
    fig = zmp_figure(ground)
    t = np.asarray(ground.samples["t_s"])
    zmp = np.asarray(ground.samples["zmp_m"])
    for col, axis in enumerate("xy"):
        ax = fig.axes[col]
        data = _lines(ax, f"zmp_{axis}")[f"zmp_{axis}"].get_xydata()
        np.testing.assert_array_equal(data, np.c_[t, zmp[:, col] * CM_PER_M])
        for key, style in (("support_sole_m", "-."), ("zmp_m", "--")):
            drawn = _hlines(ax, f"{key}_{axis}_")
            assert sorted(y for y, _ in drawn.values()) == pytest.approx(
                sorted(v * CM_PER_M for v in ground.limits[key][axis]))
            assert {s for _, s in drawn.values()} == {style}
        assert ax.get_ylabel() == f"ZMP {axis} (cm)" and ax.get_xlabel() == "time (s)"
    # The paper's sole: x in (-4, 6.8) cm, y in (-3.15, 4.15) cm.
    assert ground.limits["support_sole_m"] == {"x": [-0.04, 0.068], "y": [-0.0315, 0.0415]}
    assert "1-a" in fig.get_suptitle()


@pytest.mark.parametrize("make, key, limits, scale", [
    (joints_figure, "q_rad", "joint_rad", np.degrees(1.0)),
    (torques_figure, "tau_nm", "torque_nm", 1.0),
])
def test_each_joint_against_its_limits(ground, make, key, limits, scale):
    fig = make(ground)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == ground.joint_names
    t = np.asarray(ground.samples["t_s"])
    values = np.asarray(ground.samples[key])
    for k, (ax, name) in enumerate(zip(axes, ground.joint_names)):
        np.testing.assert_array_equal(_lines(ax, f"{key}:")[f"{key}:{name}"].get_xydata(),
                                      np.c_[t, values[:, k] * scale])
        drawn = sorted(y for y, _ in _hlines(ax, f"limit:{name}:").values())
        assert drawn == pytest.approx(sorted(v * scale for v in ground.limits[limits][name]))
        assert ("(deg)" if key == "q_rad" else "(N m)") in ax.get_ylabel()


def test_write_figures_writes_pngs(ground, half, tmp_path):
    out = tmp_path / "new" / "figs"
    paths = write_figures(half, out, original=ground)
    assert set(paths) == {"toe_path", "zmp", "joints", "torques"}
    for name, path in paths.items():
        assert path == out / f"{name}.png"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size > 10_000
        assert path.stat().st_mode & 0o044, "readable like any other output, not a private temp file"
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{n}.png" for n in paths)


def test_bad_input_is_named(ground, tmp_path):
    samples = {k: v for k, v in ground.samples.items() if k != "zmp_m"}
    with pytest.raises(SchemaError, match=r"plan.samples.zmp_m = 'missing' is invalid"):
        zmp_figure(replace(ground, samples=samples))
    out = tmp_path / "out"
    with pytest.raises(SchemaError, match="plan.samples.zmp_m"):
        write_figures(replace(ground, samples=samples), out)
    assert not out.exists(), "nothing is written when a figure cannot be drawn"
    short = dict(ground.samples, q_rad=np.asarray(ground.samples["q_rad"])[:10].tolist())
    with pytest.raises(SchemaError, match=r"plan.samples.q_rad = 'shape \(10, 13\)' is invalid"):
        joints_figure(replace(ground, samples=short))
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    with pytest.raises(InputError, match="out_dir = .*file.txt' is invalid: expected a directory"):
        write_figures(ground, a_file)


def test_failed_write_leaves_no_partial_file(ground, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    original = Figure.savefig
    calls = []

    def failing(self, fh, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            fh.write(b"\x89PNG half")
            raise OSError(28, "No space left on device")
        return original(self, fh, **kwargs)

    monkeypatch.setattr(Figure, "savefig", failing)
    with pytest.raises(OSError, match="No space left"):
        write_figures(ground, tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["toe_path.png"]
