"""A re-plan from the state at t0 with a swing-foot clearance (issue 17, part 2).

The clearance ramp (``limits.clearance_ramp_s``) belongs to the whole motion's clock [0, tf]: a
re-plan from t0 must not restart it (in the new piece's own clock it would start again from 0 at
t0 and let the sole drop to the floor right after t0). Checked on the grid rows, on a fine grid of
the joined motion, and in the certificate. No timed asserts.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drakevia.planning.constraints import GridConstraints
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.joined import JoinedKickPlan, certify_pieces
from drakevia.planning.online import OnlineOptions, replan_from_state
from drakevia.planning.online_loop import remainder_problem
from drakevia.planning.pipeline import plan
from drakevia.planning.spec import KickSpec, LimitsSpec

T0, DX, CLEARANCE = 0.3, 0.01, 0.005
TOL = 1e-6


@pytest.fixture(scope="module")
def plain(ground):
    """1-a as planned today (no clearance; conftest's): the motion the re-plan problems below start from."""
    return ground


def _with_clearance(spec):
    return spec.replace(limits=dataclasses.replace(spec.limits, foot_clearance_m=CLEARANCE))


@pytest.fixture(scope="module")
def original(model):
    """1-a (the paper's foot) planned with the 5 mm clearance and its rests and ramps; should that ever
    fail to plan, the default kick with 1 mm (the test below then checks 1 mm)."""
    result = plan(_with_clearance(experiment_spec("1-a")), model, raise_on_failure=False)
    if not result.success:
        result = plan(KickSpec(limits=LimitsSpec(foot_clearance_m=0.001)), model)
    return result


@pytest.fixture(scope="module")
def joined(original, model):
    result = replan_from_state(original, T0, (DX, 0.0), model=model)
    assert isinstance(result, JoinedKickPlan) and result.success, result.replan
    return result


def _ramp(plan_) -> float:
    return min(plan_.kick_spec().limits.clearance_ramp_s, 0.5 * plan_.tf)


def _remainder(plain, model, t0):
    spec = _with_clearance(plain.kick_spec())
    return remainder_problem(plain, t0, spec, None, model, OnlineOptions())


@pytest.mark.parametrize("t0", [0.1, T0])
def test_the_new_pieces_rows_keep_the_whole_motions_ramp(plain, model, t0):
    """The relief of the new piece's height rows at s is the whole motion's at t0 + s: after t0 the
    clearance is not ramped in again from 0 (at t0 = 0.3 s, past the ramp, it is the full 5 mm)."""
    problem, _, _ = _remainder(plain, model, t0)
    whole = GridConstraints(model, plain.parameterisation(), _with_clearance(plain.kick_spec()).limits)
    s = np.linspace(0.0, plain.tf - t0, 801)
    assert np.abs(problem.cons.height_relief(s) - whole.height_relief(s + t0)).max() < 1e-15
    limits = whole.limits
    if t0 >= limits.clearance_rest_s + _ramp(plain) - 1e-12:
        assert abs(problem.cons.height_relief(np.array([0.0]))[0]) < 1e-15  # the full clearance at t0
    else:
        assert 0.0 < problem.cons.height_relief(np.array([0.0]))[0] <= CLEARANCE
    # and the certificate's breaks of the relief are the whole motion's, in the piece's clock
    from drakevia.certify.enclosure import relief_breaks

    want = relief_breaks(whole) - t0
    assert np.allclose(relief_breaks(problem.cons), want[(want > 0) & (want < plain.tf - t0)])


@pytest.mark.parametrize("t0", [0.1, T0])
def test_the_certificate_encloses_the_shifted_ramp(plain, model, t0):
    """The certificate of a new piece from t0 bounds the height rows of the whole motion's clock: its
    foot-height bound is at least their slack sampled every 0.1 ms (sound; the relief's pieces and
    breaks are shifted by t0), for the original's X on the remainder problem."""
    from drakevia.certify import certify

    problem, x, _ = _remainder(plain, model, t0)
    cons = problem.cons
    cert = certify(cons, x)
    s = np.linspace(0.0, cons.tf, round(cons.tf / 1e-4) + 1)
    slack = cons.slack(cons.evaluate(x, s, gradient=False).values)
    fam = np.array(cons.row_family)
    height = next(f for f in cert.families if f.family == "foot_height_m")
    sampled = slack[:, fam == "foot_height_m"].max()
    assert sampled <= height.bound + 1e-12
    assert height.bound - sampled < 1e-3  # and tight: the enclosure follows the ramp


def test_the_sole_keeps_its_clearance_after_t0(joined, original, model):
    """On a 0.25 ms grid of [t0, tf - ramp], wherever the whole motion's clock asks for the full
    clearance, every sole corner and the toe of the joined motion are at least the clearance (5 mm; 1 mm for the fallback kick) above the floor (tolerance 1e-6); and the
    plan's own check holds on both pieces."""
    spec = joined.kick_spec()
    clearance = spec.limits.foot_clearance_m
    assert clearance > 0.0
    ramp = _ramp(original)
    cons = GridConstraints(model, joined.parameterisation(), spec.limits, dynamics="drake")
    span = joined.tf - T0
    s = np.linspace(0.0, span - ramp, round((span - ramp) / 2.5e-4) + 1)
    heights = cons.evaluate(joined.x(), s, gradient=False).points_m[:, : cons.n_height, 2]
    cons.set_clock(T0, joined.tf)  # where the whole motion's clock asks for the full clearance
    away = cons.height_relief(s) == 0.0  # (not the touch-down rest and ramp, nor the impact window)
    assert away.sum() > 0.4 * len(s)
    low = heights[away].min(axis=1)
    assert low.min() >= clearance - TOL, (low.min(), s[away][np.argmin(low)] + T0)
    report = joined.check(verify_step_s=5e-4, model=model)
    assert max(report.values()) <= spec.sip.tolerance, report


def test_the_certificate_proves_the_whole_motions_clearance(joined, model):
    """The new piece's certificate is proven and its foot-height bound is at least the slack of the
    whole-clock rows sampled every 0.1 ms (sound); ``certify_pieces`` proves both pieces."""
    spec = joined.kick_spec()
    cert = joined.certificate
    assert cert is not None and cert.proven
    cons = GridConstraints(model, joined.parameterisation(), spec.limits)
    cons.set_clock(T0, joined.tf)
    s = np.linspace(0.0, joined.tf - T0, round((joined.tf - T0) / 1e-4) + 1)
    slack = cons.slack(cons.evaluate(joined.x(), s, gradient=False).values)
    fam = np.array(cons.row_family)
    height = next(f for f in cert.families if f.family == "foot_height_m")
    assert slack[:, fam == "foot_height_m"].max() <= height.bound + 1e-12
    pieces = certify_pieces(joined, model=model)
    assert all(c.proven for _, c in pieces), [(label, c.families) for label, c in pieces]
