"""The certificate: sound against a 10 us grid, tight, and it catches what sampling misses."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from drakevia.certify import Certificate, CertifyOptions, certify, certify_plan
from drakevia.certify.bound import _initial, _rows
from drakevia.certify.enclosure import enclose_rows
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.model.loading import load_model
from drakevia.planning.experiments import experiment_spec, is_replan, replan_case
from drakevia.planning.pipeline import plan, prepare_problem, replan
from drakevia.planning.results import KickPlan

FINE_S = 1e-5  # the 10 us grid of the issue


@pytest.fixture(scope="module")
def model():
    return load_model()


@pytest.fixture(scope="module")
def kick(model):
    return plan(experiment_spec("1-a"), model)


@pytest.fixture(scope="module")
def cons(kick, model):
    return prepare_problem(kick.kick_spec(), model).cons


@pytest.fixture(scope="module")
def fine(kick, cons):
    """The plan's signed slack on the 10 us grid: (t, (K, R))."""
    return _fine_slack(cons, kick.x())


def _fine_slack(cons, x, step=FINE_S):
    """Signed slack (K, R) of every row (joints first, as the certificate orders them) on a fine grid."""
    lb, ub, *_ = _rows(cons)
    tf = cons.tf
    t = np.linspace(0.0, tf, round(tf / step) + 1)
    out = []
    for chunk in np.array_split(t, max(1, len(t) // 20000)):
        vals = np.hstack([cons.trajectory(x).value(chunk), cons.evaluate(x, chunk, gradient=False).values])
        out.append(np.maximum(lb - vals, vals - ub))
    return t, np.vstack(out)


def _family_max(cons, slack):
    fams = np.array(_rows(cons)[3])
    return {f: float(slack[:, fams == f].max()) for f in set(fams)}


def _check_sound(cert, cons, x, tight=True, slack=None):
    slack = _fine_slack(cons, x)[1] if slack is None else slack
    fine = _family_max(cons, slack)
    _, _, scale, fams, _ = _rows(cons)
    for fb in cert.families:
        assert fb.bound >= fine[fb.family], (fb.family, fb.bound, fine[fb.family])
        if tight:  # within 1% of the family's row scales (limit span, or |limit| for one-sided rows)
            span = scale[np.array(fams) == fb.family].max()
            assert fb.bound - fine[fb.family] <= 1e-2 * span, (fb.family, fb.bound, fine[fb.family], span)


def test_enclosures_contain_the_float_values(cons, kick):
    """Each interval's enclosure holds the row values at random points inside it, at both degrees."""
    rng = np.random.default_rng(1)
    x = kick.x() + 0.02 * rng.standard_normal(len(kick.x()))  # also off the optimum
    bd = BatchDynamics(cons.model)
    traj = cons.trajectory(x)
    for degree, count in ((1, 40), (2, 13)):
        t_lo, t_hi = _initial(cons.param.basis.breaks, count)
        enc = enclose_rows(cons, bd, bd._groups(cons._points), traj._segment_coefficients, t_lo, t_hi, degree)
        u = rng.random((len(t_lo), 6))
        u[:, 0], u[:, 1] = 0.0, 1.0  # the ends too
        ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
        vals = cons.evaluate(x, ts, gradient=False).values.reshape(len(t_lo), 6, -1)
        q = traj.value(ts).reshape(len(t_lo), 6, -1)
        assert np.all(vals >= enc.lo[:, None]) and np.all(vals <= enc.hi[:, None])
        assert np.all(q >= enc.q_lo[:, None]) and np.all(q <= enc.q_hi[:, None])
        assert np.all(np.isfinite(enc.hi[:, :cons.n]))  # the torques are bounded, not just unbounded


def test_plan_certified_sound_and_tight(kick, cons, fine):
    cert = certify(cons, kick.x())
    assert cert.proven, cert.summary()
    _check_sound(cert, cons, kick.x(), slack=fine[1])
    assert cert.failed_t_s == ()


def test_random_trajectories_near_the_limits(kick, cons):
    """Perturbed optima (active limits move to either side): bounds stay above the 10 us maxima."""
    rng = np.random.default_rng(7)
    for scale in (3e-3, 3e-2):
        x = kick.x() + scale * rng.standard_normal(len(kick.x()))
        cert = certify(cons, x, CertifyOptions(feasibility=0.0))
        slack = _fine_slack(cons, x, step=FINE_S if scale < 1e-2 else 1e-4)
        _check_sound(cert, cons, x, tight=False, slack=slack[1])
        worst = _family_max(cons, slack[1])
        for fb in cert.families:  # a family violated on the grid is never reported proven
            assert not (fb.proven and worst[fb.family] > 0)


def test_catches_a_violation_between_samples(kick, cons, fine):
    """Tighten one limit to just below a peak that falls between 1 ms samples: the 1 ms check passes,
    the certificate does not."""
    x = kick.x()
    t, slack = fine
    coarse = t[::100]  # the 1 ms grid (t has 10 us steps)
    _, _, scale, fams, names = _rows(cons)
    nj = cons.model.n
    # the row (not a joint) whose 10 us peak most exceeds its 1 ms samples, relative to its scale
    on_coarse = slack[::100]
    gap = (slack.max(0) - on_coarse.max(0)) / scale
    gap[:nj] = -np.inf
    row = int(np.argmax(gap))
    assert gap[row] > 0
    peak, sampled = slack[:, row].max(), on_coarse[:, row].max()
    delta = -0.5 * (peak + sampled)  # moved inward by this, the limit lies between the two maxima
    assert delta > 0
    k = row - nj
    t_peak = t[slack[:, row].argmax()]
    g = cons.evaluate(x, np.array([t_peak]), gradient=False).values[0, k]
    cons.lb, cons.ub = cons.lb.copy(), cons.ub.copy()
    old = cons.lb[k], cons.ub[k]
    try:
        if g - cons.ub[k] > cons.lb[k] - g:
            cons.ub[k] -= delta
        else:
            cons.lb[k] += delta
        coarse_slack = cons.slack(cons.evaluate(x, coarse, gradient=False).values)
        assert coarse_slack[:, k].max() < 0  # every 1 ms sample passes
        near = t[np.abs(t - t_peak) < 2e-3]
        assert cons.slack(cons.evaluate(x, near, gradient=False).values)[:, k].max() > 0  # violated between
        ver = cons.verify(x, coarse)  # the 1 ms check with its local refinement of near-active maxima
        missed = ver.report[fams[row]] <= 0
        cert = certify(cons, x, CertifyOptions(feasibility=0.0))
        fb = cert.family(fams[row])
        assert not fb.proven and not cert.proven
        assert fb.bound >= 0
        assert cert.failed_t_s and min(abs(np.array(cert.failed_t_s) - t_peak)) < 0.05
        print(f"row {names[row]}: peak {peak:.3e} between samples (1 ms max {sampled:.3e}); "
              f"refinement {'missed' if missed else 'found'} it; certificate bound {fb.bound:.3e}")
    finally:
        cons.lb[k], cons.ub[k] = old


def test_certificate_round_trip(kick, tmp_path, cons):
    cert = certify(cons, kick.x())
    again = Certificate.from_dict(json.loads(json.dumps(cert.to_dict())))
    assert again == cert
    withcert = KickPlan.from_dict({**kick.to_dict(), "certificate": None})
    from dataclasses import replace
    path = replace(withcert, certificate=cert).save(tmp_path / "p.json")
    loaded = KickPlan.load(path)
    assert loaded.certificate == cert and loaded.certificate.proven
    bad = cert.to_dict()
    bad["families"][0]["proven"] = not bad["families"][0]["proven"]
    with pytest.raises(Exception, match="certificate"):
        Certificate.from_dict(bad)


def test_cli_certify(kick, tmp_path):
    path = kick.save(tmp_path / "kick.json")
    def run(*a: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "drakevia", "certify", *a],
                              capture_output=True, text=True, check=False)
    ok = run(str(path))
    assert ok.returncode == 0, ok.stderr
    assert "certified" in ok.stdout and "torque_nm" in ok.stdout
    # the same motion against a lower torque limit (the plan's spec edited): not proven
    data = json.loads(path.read_text())
    data["spec"]["limits"]["torque_fraction"] *= 0.9
    tight = tmp_path / "tight.json"
    tight.write_text(json.dumps(data))
    res = run(str(tight))
    assert res.returncode == 1 and "NOT PROVEN" in res.stdout
    bad = run(str(tmp_path / "missing.json"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "plan file" in bad.stderr
    neg = run(str(path), "--feasibility", "-1")
    assert neg.returncode == 2 and "feasibility" in neg.stderr


@pytest.mark.slow
def test_all_twelve_cases_certified_and_sound(model):
    """Regression: every plan and re-plan of Tables 1 and 2 is certified, soundly and tightly."""
    from drakevia.planning.experiments import EXPERIMENTS

    plans = {}
    for name in EXPERIMENTS:
        if not is_replan(name):
            plans[name] = plan(experiment_spec(name), model)
    for name in list(plans):
        case = replan_case(name + "'")
        plans[name + "'"] = replan(plans[name], scale=case.scale, model=model, name=name + "'")
    for name, p in plans.items():
        cons = prepare_problem(p.kick_spec(), model).cons
        cert = certify_plan(p, cons=cons)
        assert cert.proven, (name, cert.summary())
        _check_sound(cert, cons, p.x())
