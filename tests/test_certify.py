"""The certificate: sound against a 10 us grid, tight, and it catches what sampling misses."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from drakevia.certify import Certificate, CertifyOptions, certify, certify_plan
from drakevia.certify.bound import _initial, _rows
from drakevia.certify.enclosure import enclose_rows
from drakevia.model.batch_dynamics import BatchDynamics
from drakevia.planning.experiments import experiment_spec, is_replan, replan_case
from drakevia.planning.pipeline import plan, prepare_problem, replan
from drakevia.planning.results import KickPlan

# every test here runs with the compiled and with the numpy Taylor-model pass (conftest.passes)
pytestmark = pytest.mark.usefixtures("passes")

FINE_S = 1e-5  # the 10 us grid of the issue


@pytest.fixture(scope="module")
def kick(ground):
    """Table 1's 1-a, as plan() returns it (the session's)."""
    return ground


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
        if fb.family == "joint_velocity_rad_s":  # exact rate extrema (limits.joint_velocity), not a row
            t = np.linspace(0.0, cons.tf, round(cons.tf / FINE_S) + 1)
            rates = np.abs(cons.trajectory(x).value(t, 1)) - cons.model.velocity_limits_rad_s
            assert fb.bound >= rates.max() and fb.bound - rates.max() <= 1e-3, (fb.bound, rates.max())
            continue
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
    for degree, count in ((1, 40), (2, 13), (3, 13)):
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


def test_enclosures_hold_the_foot_clearance_relief(kick, model):
    """With a foot clearance, the height rows add clearance x (1 - ramp(t)): enclosed too, at every t."""
    from drakevia.certify.enclosure import relief_breaks
    from drakevia.planning.constraints import GridConstraints

    limits = replace(kick.kick_spec().limits, foot_clearance_m=0.01, clearance_ramp_s=0.2)
    cons = GridConstraints(model, kick.parameterisation(), limits)
    x, bd, rng = kick.x(), BatchDynamics(model), np.random.default_rng(3)
    t_lo, t_hi = _initial(np.union1d(cons.param.basis.breaks, relief_breaks(cons)), 64)
    enc = enclose_rows(cons, bd, bd._groups(cons._points), cons.trajectory(x)._segment_coefficients,
                       t_lo, t_hi, 2)
    u = rng.random((len(t_lo), 20))
    u[:, 0], u[:, 1] = 0.0, 1.0
    ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
    vals = cons.evaluate(x, ts, gradient=False).values.reshape(len(t_lo), 20, -1)
    assert np.all(vals >= enc.lo[:, None]) and np.all(vals <= enc.hi[:, None])
    cert = certify(cons, x, CertifyOptions(feasibility=0.0))  # 1-a was planned without the clearance
    assert not cert.family("foot_height_m").proven and cert.family("foot_height_m").sampled > 0


def test_plan_certified_sound_and_tight(kick, cons, fine):
    assert kick.success and kick.certificate is not None and kick.certificate.proven  # plan() attached it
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
            assert not (fb.proven and worst.get(fb.family, fb.sampled) > 0)  # rates: exact (sampled)


def _close_via_points(kick, model, seed, gaps=(6e-4, 1.2e-3), sigma=0.05):
    """Constraints and X of a trajectory with three via points 0.6 ms apart (velocities drawn near the
    plan's): its torques have features narrower than the 1 ms check's spacing."""
    from drakevia.planning.constraints import GridConstraints
    from drakevia.trajectory.minjerk import MinJerkBasis
    from drakevia.trajectory.parameterisation import ViaPointParameterisation

    t0 = kick.t_via[0]
    times = (t0, *(t0 + g for g in gaps))
    param = ViaPointParameterisation(MinJerkBasis(kick.tf, times), np.array(kick.start_positions_rad),
                                     np.array(kick.end_positions_rad), 0)
    cons = GridConstraints(model, param, kick.kick_spec().limits)
    rng = np.random.default_rng(seed)
    q, v = np.array(kick.via_positions_rad[0]), np.array(kick.via_velocities_rad_s[0])
    parts, prev = [q, v], t0
    for t in times[1:]:
        vn = np.array(kick.via_velocities_rad_s[0]) + sigma * rng.standard_normal(model.n)
        q, v, prev = q + (t - prev) * 0.5 * (v + vn), vn, t
        parts += [q, v]
    return cons, np.concatenate(parts)


def test_catches_a_violation_between_samples(kick, model):
    """A torque peak between 1 ms samples that the 1 ms check and its refinement of local maxima miss:
    the limit is set just below it (every other row's limit opened); the certificate does not prove it."""
    nj = model.n
    for seed in range(6):
        cons, x = _close_via_points(kick, model, seed)
        t = np.linspace(0.0, cons.tf, round(cons.tf / FINE_S) + 1)
        vals = np.vstack([cons.evaluate(x, c, gradient=False).values for c in np.array_split(t, 10)])
        coarse = t[::100]  # the 1 ms grid (t has 10 us steps)
        tau = vals[:, :nj]
        # each torque row's upper limit just below its 10 us maximum: what does the 1 ms check find?
        cons.lb, cons.ub = np.full(cons.r, -np.inf), np.full(cons.r, np.inf)
        cons.ub[:nj] = tau.max(0) - 1e-12
        ver = cons.verify(x, coarse)
        found = tau[::100].max(0) - cons.ub[:nj]
        for c, ps in zip(ver.peak_rows, ver.peak_slack):
            if c < nj:
                found[c] = max(found[c], ps)
        k = int(np.argmax(-found / cons.row_scale[:nj]))
        if -found[k] > 1e-3 * cons.row_scale[k]:  # missed by more than 0.1% of the limit span
            break
    else:
        pytest.fail("no torque peak missed by the 1 ms check in the drawn trajectories")
    peak, checked = tau[:, k].max(), tau[:, k].max() + found[k]
    t_peak = t[int(np.argmax(tau[:, k]))]
    cons.ub = np.full(cons.r, np.inf)
    cons.ub[k] = 0.5 * (peak + checked)  # between what the check sees and the true peak
    assert cons.slack(cons.evaluate(x, coarse, gradient=False).values)[:, k].max() < 0  # 1 ms samples pass
    ver = cons.verify(x, coarse)  # ... and so does the refinement of the near-active local maxima
    assert ver.report["torque_nm"] <= 0, ver.report
    assert peak - cons.ub[k] > 0  # but the 10 us grid shows the violation
    cert = certify(cons, x, CertifyOptions(feasibility=0.0))
    fb = cert.family("torque_nm")
    assert not fb.proven and not cert.proven
    assert fb.bound >= peak - cons.ub[k]  # sound: at least the violation the fine grid sees
    assert cert.failed_t_s and min(abs(np.array(cert.failed_t_s) - t_peak)) < 2e-3
    print(f"seed {seed}, {cons.row_names[k]}: peak {peak:.4f} N m at {t_peak:.5f} s, 1 ms check + refinement "
          f"{checked:.4f}, limit {cons.ub[k]:.4f}; certificate bound {fb.bound:.3e} N m, not proven")


def test_rows_without_an_enclosure_are_never_proven(kick, model):
    """A row family the certificate cannot enclose (e.g. rows added to GridConstraints later) is
    reported not proven, with a note, and does not send the search down to its budget."""
    from drakevia.planning.constraints import GridConstraints

    cons = GridConstraints(model, kick.parameterisation(), kick.kick_spec().limits)
    cons.lb, cons.ub = np.append(cons.lb, 0.0), np.append(cons.ub, np.inf)
    cons.row_family = [*cons.row_family, "ball_distance_m"]
    cons.row_names = [*cons.row_names, "ball distance"]
    cons.row_scale = np.append(cons.row_scale, 1e-2)
    cert = certify(cons, kick.x())
    assert not cert.proven and not cert.family("ball_distance_m").proven
    assert all(f.proven for f in cert.families if f.family != "ball_distance_m")
    assert cert.rounds < CertifyOptions().max_rounds and any("no enclosure" in n for n in cert.notes)
    assert cert.failed_t_s == ()  # nothing a grid point could fix
    Certificate.from_dict(json.loads(json.dumps(cert.to_dict(), allow_nan=False)))


def test_certificate_round_trip(kick, tmp_path, cons):
    cert = certify(cons, kick.x())
    again = Certificate.from_dict(json.loads(json.dumps(cert.to_dict())))
    assert again == cert
    withcert = KickPlan.from_dict({**kick.to_dict(), "certificate": None})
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


@pytest.fixture(scope="session")
def twelve(model, ground, air, half):
    """The twelve plans and re-plans of Tables 1 and 2, as plan() and replan() return them."""
    from drakevia.planning.experiments import experiment_names

    plans = {"1-a": ground, "2-a": air, "1-a'": half}
    for name in experiment_names(include_replans=False):
        if name not in plans:
            plans[name] = plan(experiment_spec(name), model)
    for name in [n for n in plans if not is_replan(n)]:
        if name + "'" not in plans:
            case = replan_case(name + "'")
            plans[name + "'"] = replan(plans[name], scale=case.scale, model=model, name=name + "'")
    return model, plans


@pytest.mark.slow
def test_all_twelve_cases_certified_sound_and_tight(twelve):
    """Regression: every plan and re-plan of Tables 1 and 2 succeeds certified (plan()/replan() attach
    the certificate); each family's bound is >= its 10 us maximum and within 1% of its limit span; the
    certificate is deterministic."""
    model, plans = twelve
    assert len(plans) == 12
    for name, p in plans.items():
        assert p.success and p.certificate is not None and p.certificate.proven, (name, p.notes)
        cons = prepare_problem(p.kick_spec(), model).cons
        again = certify_plan(p, cons=cons)
        assert [f.bound for f in certify_plan(p, cons=cons).families] == [f.bound for f in again.families]
        # plan() attached the same certificate, to rounding (it may have used the other Taylor-model pass)
        np.testing.assert_allclose([f.bound for f in again.families], [f.bound for f in p.certificate.families],
                                   rtol=1e-8, atol=1e-12)
        _check_sound(p.certificate, cons, p.x())


def test_sip_loop_adds_the_certificate_failures_to_its_grid(kick, model):
    """Where the certificate fails, the loop adds the failing times to its grid and solves again."""
    from drakevia.certify import problem_certifier
    from drakevia.planning.guess import initial_guess
    from drakevia.planning.program import ViaPointProgram
    from drakevia.planning.sip import SipLoop

    problem = prepare_problem(kick.kick_spec(), model)
    real = problem_certifier(problem)
    calls: list = []

    def certifier(x):
        cert = real(x)
        if calls:
            return cert
        calls.append(cert)  # the first time: as if torque were unproven near t = 0.4321 s
        fams = tuple(replace(f, bound=1.0, proven=False) if f.family == "torque_nm" else f
                     for f in cert.families)
        return replace(cert, families=fams, proven=False, failed_t_s=(0.4321,))

    x0 = initial_guess(problem)
    prog = ViaPointProgram(problem.cons, problem.task, x0, np.ones(problem.param.n_x, bool))
    loop = SipLoop(prog, problem.cons, problem.spec.sip, problem.spec.solver, certifier=certifier)
    result = loop.run(x0)
    assert len(calls) == 1 and result.certificate.proven
    assert np.min(np.abs(loop.grid - 0.4321)) < 1e-9  # the failing time joined the grid
    assert result.rounds >= 2


def test_torsion_rows_are_enclosed_sound_and_tight(kick, model):
    """The support foot's torsion rows (limits.torsion_coefficient_m, issue 14) have an enclosure like
    every other row: inside each interval it holds the sampled values, and on a 10 us grid the family's
    bound is above the true maximum and within 1% of the limit span. At a coefficient the plan exceeds,
    the family is reported not proven, with the intervals to add."""
    from drakevia.planning.constraints import GridConstraints

    x, traj = kick.x(), kick.parameterisation()
    fine_t = np.linspace(0.0, kick.tf, round(kick.tf / FINE_S) + 1)
    probe = GridConstraints(model, traj, replace(kick.kick_spec().limits, torsion_coefficient_m=1.0))
    col = probe.row_family.index("torsion_m")
    peak = float(np.abs(probe.evaluate(x, fine_t, gradient=False).values[:, col]).max())
    for mu_t in (1.5 * peak, 0.8 * peak):
        cons = GridConstraints(model, traj, replace(kick.kick_spec().limits, torsion_coefficient_m=mu_t))
        bd, rng = BatchDynamics(model), np.random.default_rng(4)
        t_lo, t_hi = _initial(cons.param.basis.breaks, 24)
        enc = enclose_rows(cons, bd, bd._groups(cons._points), cons.trajectory(x)._segment_coefficients,
                           t_lo, t_hi, 3)
        ts = (t_lo[:, None] + rng.random((len(t_lo), 8)) * (t_hi - t_lo)[:, None]).ravel()
        vals = cons.evaluate(x, ts, gradient=False).values.reshape(len(t_lo), 8, -1)[:, :, col]
        assert np.all(vals >= enc.lo[:, None, col]) and np.all(vals <= enc.hi[:, None, col])
        cert = certify(cons, x)
        fam = cert.family("torsion_m")
        assert fam.bound >= peak - mu_t and fam.bound - (peak - mu_t) <= 1e-2 * 2 * mu_t, (fam.bound, peak, mu_t)
        assert fam.proven == (mu_t > peak)
        assert cert.proven == (mu_t > peak) and (mu_t > peak or len(cert.failed_t_s) > 0)
