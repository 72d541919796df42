"""The certificate of the foot-ball rows (ball_distance_m): sound against sampling, and tight."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.ball.sdf import box_point_distance
from drakevia.certify import CertifyOptions, certify
from drakevia.certify.ball import box_distance_bounds
from drakevia.certify.bound import _initial, _rows
from drakevia.certify.enclosure import enclose_rows
from drakevia.model.batch_dynamics import BatchDynamics

# every test here runs with the compiled and with the numpy Taylor-model pass (conftest.passes)
pytestmark = pytest.mark.usefixtures("passes")


def _ball_aware(name: str):
    from drakevia.planning.experiments import experiment_spec

    spec = experiment_spec(name)
    return spec.replace(impact=dataclasses.replace(spec.impact, contact="surface"),
                        limits=dataclasses.replace(spec.limits, ball_clearance=True))


@pytest.fixture(scope="module")
def problem(model):
    from drakevia.planning.problem import prepare_problem

    return prepare_problem(_ball_aware("2-a"), model)


def test_box_distance_bounds_hold_every_point_of_the_region():
    """Random boxes and random regions of d (inside, across faces, edges and corners): the bounds hold
    the exact signed distance of every sampled point, and are exact for a single point."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        half = rng.uniform(0.01, 0.1, 3)
        centre = rng.uniform(-0.15, 0.15, 3)
        width = rng.uniform(0.0, 0.05, 3) * (rng.random() < 0.8)
        lo, hi = centre - width, centre + width
        blo, bhi = box_distance_bounds(lo, hi, half)
        pts = lo + rng.random((200, 3)) * (hi - lo)
        corners = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])])
        phi, _, _ = box_point_distance(np.vstack([pts, corners]), np.zeros(3), half)
        assert np.all(phi >= blo) and np.all(phi <= bhi), (lo, hi, half)
        if not width.any():
            assert bhi - blo < 1e-12 and abs(blo - phi[0]) < 1e-12


def test_ball_row_enclosures_contain_the_sampled_values(problem):
    """Each interval's enclosure of the foot-ball row (on before t_via, the constant OFF_M from it)
    holds the row's values at random points and at both ends, off the optimum too."""
    from drakevia.planning.guess import initial_guess

    cons = problem.cons
    col = cons.row_family.index("ball_distance_m")
    rng = np.random.default_rng(5)
    bd = BatchDynamics.of(cons.model)
    for x in (initial_guess(problem), initial_guess(problem) + 0.02 * rng.standard_normal(cons.n_x)):
        t_lo, t_hi = _initial(cons.param.basis.breaks, 40)
        enc = enclose_rows(cons, bd, bd._groups(cons._points), cons.trajectory(x)._segment_coefficients,
                           t_lo, t_hi, 3)
        u = rng.random((len(t_lo), 12))
        u[:, 0], u[:, 1] = 0.0, 1.0
        ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
        vals = cons.evaluate(x, ts, gradient=False).values.reshape(len(t_lo), 12, -1)
        assert np.all(vals >= enc.lo[:, None]) and np.all(vals <= enc.hi[:, None])
        before = t_lo < cons.ball.t_via_s
        assert np.all(np.isfinite(enc.lo[before, col]))  # a real bound, not the unbounded placeholder
        mid = cons.evaluate(x, 0.5 * (t_lo + t_hi), gradient=False).values[:, col]
        assert np.all(enc.reach_hi[:, col] <= mid) and np.all(mid <= enc.reach_lo[:, col])  # reached there
        width = (enc.hi - enc.lo)[:, col]
        assert np.all(width[t_hi < cons.ball.t_via_s] < 0.2) and np.all(width[~before] < 1e-12)  # not trivial


def _fine(cons, x, step=1e-5):
    """Signed slack (K, R) of every row on a fine grid (joints first, as the certificate orders them)."""
    lb, ub, *_ = _rows(cons)
    t = np.linspace(0.0, cons.tf, round(cons.tf / step) + 1)
    out = []
    for chunk in np.array_split(t, max(1, len(t) // 20000)):
        vals = np.hstack([cons.trajectory(x).value(chunk), cons.evaluate(x, chunk, gradient=False).values])
        out.append(np.maximum(lb - vals, vals - ub))
    return np.vstack(out)


@pytest.mark.slow
def test_ball_aware_plan_certified_sound_and_tight(model):
    """A ball-aware air kick (2-a with the foot-ball rows) succeeds certified, foot-ball rows included;
    every family's bound is >= its 10 us maximum and within 1% of its scale; perturbed trajectories
    stay sound and a family violated on the grid is never proven."""
    from drakevia.planning.pipeline import plan, prepare_problem

    kick = plan(_ball_aware("2-a"), model)
    assert kick.success and kick.certificate is not None and kick.certificate.proven, kick.notes
    assert kick.certificate.family("ball_distance_m").proven
    cons = prepare_problem(kick.kick_spec(), model).cons
    _, _, scale, fams, _ = _rows(cons)
    fams = np.array(fams)
    rng = np.random.default_rng(2)
    for noise in (0.0, 3e-3, 3e-2):
        x = kick.x() + noise * rng.standard_normal(cons.n_x)
        cert = kick.certificate if noise == 0.0 else certify(cons, x, CertifyOptions(feasibility=0.0))
        slack = _fine(cons, x, 1e-5 if noise < 1e-2 else 1e-4)
        for fb in cert.families:
            worst = float(slack[:, fams == fb.family].max())
            assert fb.bound >= worst, (noise, fb.family, fb.bound, worst)
            assert not (fb.proven and worst > cert.feasibility)
            if noise == 0.0:
                assert fb.bound - worst <= 1e-2 * scale[fams == fb.family].max(), (fb.family, fb.bound, worst)
