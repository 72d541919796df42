"""Tests of the via-point minimum-jerk trajectory (paper Eqs. 1-3, A1, B10)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import Polynomial as NpPoly

from drakevia.errors import InputError
from drakevia.trajectory.minjerk import (
    CONDITION_LAYOUT,
    Extrema,
    MinJerkBasis,
    ViaPointTrajectory,
    condition_vector,
)


def random_case(seed: int, m: int | None = None, n: int | None = None,
                boundary: bool = True) -> ViaPointTrajectory:
    """Random but physically scaled case: via gaps >= 0.08 tf, rates ~ 1/tf^k."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(0, 5)) if m is None else m
    n = int(rng.integers(1, 8)) if n is None else n
    tf = float(rng.uniform(0.5, 3.0))
    while True:
        via = np.sort(rng.uniform(0.05, 0.95, m))
        if m == 0 or np.diff(np.r_[0.0, via, 1.0]).min() > 0.08:
            break
    kw = {}
    if boundary:
        kw = dict(start_vel=rng.normal(size=n) / tf, start_acc=rng.normal(size=n) / tf ** 2,
                  end_vel=rng.normal(size=n) / tf, end_acc=rng.normal(size=n) / tf ** 2)
    return ViaPointTrajectory.build(tf, via * tf, rng.normal(size=n), rng.normal(size=n),
                                    rng.normal(size=(m, n)), rng.normal(size=(m, n)) / tf, **kw)


def one_sided_limit(traj: ViaPointTrajectory, t: float, k: int, side: int, delta: float) -> np.ndarray:
    """Exact one-sided limit of the k-th derivative at t from value() at t + side*delta:
    inside a segment theta is a quintic, so its Taylor series of order 5 - k is exact."""
    s = t + side * delta
    return sum((-side * delta) ** j / np.prod(np.arange(1, j + 1)) * traj.value(s, k + j)[0]
               for j in range(6 - k))


def paper_eval(traj: ViaPointTrajectory, t: np.ndarray) -> np.ndarray:
    """Eq. 3 evaluated literally from the coefficients."""
    c = traj.coefficients
    out = sum(c[:, k][None] * t[:, None] ** k for k in range(6))
    for i, ti in enumerate(traj.via_times):
        x = np.maximum(t - ti, 0.0)[:, None]
        out = out + c[:, 6 + 2 * i] * x ** 4 / 24 + c[:, 7 + 2 * i] * x ** 5 / 120
    return out


def gauss_nodes(breaks: np.ndarray, per: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(per)
    a, b = breaks[:-1, None], breaks[1:, None]
    return (0.5 * (a + b) + 0.5 * (b - a) * x).ravel(), (0.5 * (b - a) * w).ravel()


# ---------------------------------------------------------------- m = 0 (Appendix A)

def test_m0_is_classical_minimum_jerk():
    rng = np.random.default_rng(1)
    tf, th0, thf = 1.7, rng.normal(size=4), rng.normal(size=4)
    traj = ViaPointTrajectory.build(tf, [], th0, thf, None, None)
    t = np.linspace(0, tf, 101)
    s = (t / tf)[:, None]
    np.testing.assert_allclose(traj.value(t), th0 + (thf - th0) * (10 * s**3 - 15 * s**4 + 6 * s**5),
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(traj.jerk_cost(), 360 * (thf - th0) ** 2 / tf ** 5, rtol=1e-13)
    assert traj.multipliers().shape == (4, 0, 2)


def test_m0_general_boundaries_match_direct_6x6_solve():
    rng = np.random.default_rng(2)
    tf = 0.9
    b = rng.normal(size=(3, 6))
    traj = ViaPointTrajectory.build(tf, (), b[:, 0], b[:, 3], None, None, start_vel=b[:, 1],
                                    start_acc=b[:, 2], end_vel=b[:, 4], end_acc=b[:, 5])
    k = np.arange(6)
    rows = [np.where(k >= d, [np.prod(np.arange(kk - d + 1, kk + 1)) * t ** max(kk - d, 0)
                              for kk in k], 0.0) for t in (0.0, tf) for d in range(3)]
    a = np.linalg.solve(np.array(rows), b.T).T
    np.testing.assert_allclose(traj.coefficients, a, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- conditions and structure

@pytest.mark.parametrize("seed", range(12))
def test_all_conditions_hold(seed):
    traj = random_case(seed)
    b, tf = traj.conditions, traj.tf
    scale = np.abs(b).max() * max(1.0, tf ** 2) + 1e-300
    ends = np.array([0.0, tf])
    for d in range(3):  # start/end position, velocity, acceleration
        got = traj.value(ends, d)
        np.testing.assert_allclose(got, b[:, [d, 3 + d]].T, rtol=0, atol=1e-12 * scale / tf ** d)
    if traj.basis.m:
        vt = np.array(traj.via_times)
        np.testing.assert_allclose(traj.value(vt, 0), b[:, 6::2].T, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(traj.value(vt, 1), b[:, 7::2].T, rtol=0, atol=1e-12 * scale / tf)


def test_condition_vector_layout():
    basis = MinJerkBasis(2.0, (0.5, 1.5))
    b = condition_vector(basis, [1, 2], [3, 4], [[5, 6], [7, 8]], [[9, 10], [11, 12]],
                         start_vel=[13, 14], start_acc=[15, 16], end_vel=[17, 18], end_acc=[19, 20])
    assert CONDITION_LAYOUT[:6] == ("start_pos", "start_vel", "start_acc", "end_pos", "end_vel", "end_acc")
    np.testing.assert_array_equal(b[0], [1, 13, 15, 3, 17, 19, 5, 9, 7, 11])
    np.testing.assert_array_equal(b[1], [2, 14, 16, 4, 18, 20, 6, 10, 8, 12])
    assert b.dtype == np.float64 and basis.n_conditions == 10 and basis.m == 2
    zero = condition_vector(basis, [1], [3], [[5], [7]], [[9], [11]])
    np.testing.assert_array_equal(zero[0, [1, 2, 4, 5]], 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_continuity_and_multipliers_are_derivative_jumps(seed):
    traj = random_case(100 + seed, m=[1, 2, 3, 4, 2, 3][seed])
    mult = traj.multipliers()
    np.testing.assert_array_equal(mult[..., 0], traj.coefficients[:, 7::2])  # pi_i1
    np.testing.assert_array_equal(mult[..., 1], traj.coefficients[:, 6::2])  # pi_i2
    delta = 1e-3 * traj.tf
    for i, ti in enumerate(traj.via_times):
        lim = {side: [one_sided_limit(traj, ti, k, side, delta) for k in range(6)] for side in (-1, 1)}
        for k in range(4):  # position .. jerk continuous (B10)
            scale = np.abs(traj.value(np.linspace(0, traj.tf, 200), k)).max()
            np.testing.assert_allclose(lim[1][k], lim[-1][k], rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(lim[-1][0], traj.conditions[:, 6 + 2 * i], atol=1e-10)
        np.testing.assert_allclose(lim[-1][1] * traj.tf, traj.conditions[:, 7 + 2 * i] * traj.tf,
                                   atol=1e-9)
        for k, which in ((4, 1), (5, 0)):  # 4th jump = pi_i2, 5th jump = pi_i1
            scale = np.abs(mult[:, i, which]).max()
            np.testing.assert_allclose(lim[1][k] - lim[-1][k], mult[:, i, which], rtol=0,
                                       atol=1e-8 * scale)
            # at t_i itself derivatives 4 and 5 return the right-hand limit
            np.testing.assert_allclose(traj.value(ti, k)[0], lim[1][k], rtol=0, atol=1e-8 * scale)


@pytest.mark.parametrize("seed", range(6))
def test_coefficients_reproduce_eq3_and_satisfy_paper_system(seed):
    traj = random_case(200 + seed, m=seed % 5)
    t = np.random.default_rng(seed).uniform(0, traj.tf, 300)
    c = np.abs(traj.coefficients).max()
    np.testing.assert_allclose(paper_eval(traj, t), traj.value(t), rtol=0,
                               atol=1e-13 * c * max(1, traj.tf) ** 5)
    # A (truncated-power rows at the condition times) @ A^-1 == I
    basis = traj.basis
    tt = [0, 0, 0, basis.tf, basis.tf, basis.tf] + [x for x in basis.via_times for _ in (0, 1)]
    dd = [0, 1, 2, 0, 1, 2] + [0, 1] * basis.m
    rows = []
    for t0, d in zip(tt, dd):
        r = [np.prod(np.arange(k - d + 1, k + 1)) * t0 ** (k - d) if k >= d else 0.0 for k in range(6)]
        for ti in basis.via_times:
            for p in (4, 5):
                e = p - d
                r.append(max(t0 - ti, 0.0) ** e / np.prod(np.arange(1, e + 1)) if t0 > ti else 0.0)
        rows.append(r)
    a = np.array(rows)
    ainv = basis.condition_to_coefficients()
    resid = a @ ainv - np.eye(basis.n_conditions)
    assert np.abs(resid).max() <= 1e-12 * np.abs(a).max() * np.abs(ainv).max()


def test_linear_map_property_same_for_every_joint():
    traj = random_case(7, m=2, n=5)
    t = np.linspace(0, traj.tf, 57)
    for d in range(6):
        M = traj.basis.maps(t, d)
        assert M.shape == (57, traj.basis.n_conditions)
        np.testing.assert_array_equal(M @ traj.conditions.T, traj.value(t, d))
        for j in range(traj.n_joints):
            single = ViaPointTrajectory(traj.basis, traj.conditions[j:j + 1])
            np.testing.assert_allclose(single.value(t, d)[:, 0], traj.value(t, d)[:, j],
                                       rtol=1e-14, atol=1e-14 * np.abs(M).max())


# ---------------------------------------------------------------- optimality (Eq. A1)

@pytest.mark.parametrize("seed", range(8))
def test_admissible_perturbations_increase_jerk_cost(seed):
    rng = np.random.default_rng(300 + seed)
    traj = random_case(300 + seed, m=seed % 5, n=3)
    tf, vt = traj.tf, traj.via_times
    nodes, weights = gauss_nodes(traj.basis.breaks, 24)
    jerk = traj.value(nodes, 3)
    c0 = traj.jerk_cost()
    for _ in range(5):
        phi = NpPoly([0, 0, 0, 1]) * NpPoly([tf, -1]) ** 3 * NpPoly(rng.normal(size=3))
        for ti in vt:
            phi = phi * NpPoly([-ti, 1]) ** 2
        phi3 = phi.deriv(3)(nodes)[:, None]
        cross = weights @ (jerk * phi3)  # first variation, must vanish at the optimum
        quad = 0.5 * weights @ phi3[:, 0] ** 2
        assert np.all(np.abs(cross) <= 1e-9 * np.sqrt(2 * c0 * 2 * quad) + 1e-300)
        for delta in (-1.0, -1e-3, 1e-3, 0.1):
            eps = delta * np.sqrt(c0 / quad)
            cost = 0.5 * weights @ (jerk + eps * phi3) ** 2
            assert np.all(cost > c0)
            np.testing.assert_allclose(cost - c0, eps ** 2 * quad, rtol=1e-5)


def discrete_min_jerk(traj: ViaPointTrajectory, n_steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Independent solve: jerk piecewise constant on n_steps equal intervals, states
    integrated exactly, boundary and via conditions imposed exactly, minimum norm."""
    b, tf = traj.conditions, traj.tf
    h = tf / n_steps
    a_k = np.arange(n_steps) * h
    b_k = a_k + h

    def rows(t: float) -> np.ndarray:  # (3, n_steps): pos, vel, acc response at grid time t
        full = b_k <= t + 1e-12 * tf
        r = np.zeros((3, n_steps))
        r[0, full] = ((t - a_k[full]) ** 3 - (t - b_k[full]) ** 3) / 6
        r[1, full] = ((t - a_k[full]) ** 2 - (t - b_k[full]) ** 2) / 2
        r[2, full] = h
        return r

    def free(t: float) -> np.ndarray:  # (3, n_joints) response to the start state
        p0, v0, a0 = b[:, 0], b[:, 1], b[:, 2]
        return np.stack([p0 + v0 * t + a0 * t * t / 2, v0 + a0 * t, a0])

    m_rows, rhs = [rows(tf)], [b[:, 3:6].T - free(tf)]
    for i, ti in enumerate(traj.via_times):
        m_rows.append(rows(ti)[:2])
        rhs.append(b[:, 6 + 2 * i:8 + 2 * i].T - free(ti)[:2])
    u = np.linalg.lstsq(np.concatenate(m_rows), np.concatenate(rhs), rcond=None)[0]
    grid = np.linspace(0, tf, 41)
    pos = np.stack([free(t)[0] + rows(t)[0] @ u for t in grid])
    return 0.5 * h * (u ** 2).sum(0), grid, pos


@pytest.mark.parametrize("seed", range(4))
def test_matches_discretised_least_jerk_problem(seed):
    n_steps = 3000
    rng = np.random.default_rng(400 + seed)
    m = [0, 1, 2, 3][seed]
    tf = float(rng.uniform(0.6, 2.0))
    via = np.sort(rng.choice(np.arange(300, 2701, 200), size=m, replace=False)) * tf / n_steps
    n = 4
    traj = ViaPointTrajectory.build(tf, via, rng.normal(size=n), rng.normal(size=n),
                                    rng.normal(size=(m, n)), rng.normal(size=(m, n)) / tf,
                                    start_vel=rng.normal(size=n) / tf, end_acc=rng.normal(size=n))
    cost_d, grid, pos = discrete_min_jerk(traj, n_steps)
    exact = traj.jerk_cost()
    assert np.all(cost_d >= exact * (1 - 1e-12))  # the discrete optimum is admissible
    np.testing.assert_allclose(cost_d, exact, rtol=1e-3)
    np.testing.assert_allclose(pos, traj.value(grid), atol=1e-4 * np.abs(pos).max())


@pytest.mark.parametrize("seed", range(5))
def test_jerk_cost_matches_fine_quadrature(seed):
    traj = random_case(500 + seed)
    t = np.linspace(0, traj.tf, 200001)
    jerk2 = traj.value(t, 3) ** 2
    simpson = (jerk2[0:-1:2] + 4 * jerk2[1::2] + jerk2[2::2]).sum(0) * (t[1] - t[0]) / 3
    np.testing.assert_allclose(traj.jerk_cost(), 0.5 * simpson, rtol=1e-8)


# ---------------------------------------------------------------- derivatives and evaluation

@pytest.mark.parametrize("seed", range(5))
def test_derivatives_match_finite_differences(seed):
    traj = random_case(600 + seed)
    rng = np.random.default_rng(seed)
    h = 1e-5 * traj.tf
    t = rng.uniform(2 * h, traj.tf - 2 * h, 200)
    vt = np.array(traj.via_times)
    if vt.size:  # central differences of d >= 4 must not straddle a jump
        t = t[np.abs(t[:, None] - vt[None, :]).min(1) > 3 * h]
    grid = np.linspace(0, traj.tf, 1000)
    for d in range(1, 6):
        fd = (traj.value(t + h, d - 1) - traj.value(t - h, d - 1)) / (2 * h)
        scale = np.abs(traj.value(grid, d)).max()
        np.testing.assert_allclose(traj.value(t, d), fd, rtol=0, atol=1e-6 * scale)


def test_sample_and_segment_index():
    traj = random_case(8, m=2, n=3)
    t = np.array([0.0, traj.via_times[0], 0.5 * sum(traj.via_times), traj.via_times[1], traj.tf])
    np.testing.assert_array_equal(traj.basis.segment_index(t), [0, 1, 1, 2, 2])
    out = traj.sample(t)
    assert set(out) == {"t_s", "q_rad", "qd_rad_s", "qdd_rad_s2", "jerk_rad_s3"}
    for d, key in enumerate(("q_rad", "qd_rad_s", "qdd_rad_s2", "jerk_rad_s3")):
        assert out[key].shape == (5, 3)
        np.testing.assert_array_equal(out[key], traj.value(t, d))
    assert traj.value(0.3 * traj.tf).shape == (1, 3)
    assert traj.n_joints == 3 and traj.basis.maps(0.1, 2).shape == (1, 10)
    with pytest.raises(ValueError):
        traj.conditions[0, 0] = 1.0  # read-only


@pytest.mark.parametrize("seed", range(4))
def test_piecewise_polynomial_is_exact(seed):
    traj = random_case(700 + seed, m=seed)
    pp = traj.to_piecewise_polynomial()
    np.testing.assert_allclose(pp.get_segment_times(), traj.basis.breaks, rtol=0, atol=0)
    t = np.r_[np.random.default_rng(seed).uniform(0, traj.tf, 50), 0.0, traj.tf]
    for d in range(4):
        ref = traj.value(t, d)
        der = pp.derivative(d) if d else pp
        got = np.array([der.value(x)[:, 0] for x in t])
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * max(1.0, np.abs(ref).max()))


# ---------------------------------------------------------------- extrema

@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("derivative", [0, 1, 2])
def test_extrema_bracket_sampled_search(seed, derivative):
    traj = random_case(800 + seed, m=seed % 4, n=4, boundary=seed % 2 == 0)
    ext = traj.extrema(derivative)
    assert isinstance(ext, Extrema) and ext.max.shape == (4,)
    t = np.linspace(0, traj.tf, int(round(traj.tf / 1e-5)) + 1)
    v = traj.value(t, derivative)
    scale = np.abs(v).max()
    assert np.all(ext.max >= v.max(0) - 1e-12 * scale)
    assert np.all(ext.min <= v.min(0) + 1e-12 * scale)
    # a sampled search misses an interior extremum by at most max|f''| (dt/2)^2 / 2
    curv = np.abs(traj.value(t[::10], derivative + 2)).max()
    sample_tol = curv * (t[1] - t[0]) ** 2 / 8 * 1.01 + 1e-12 * scale
    np.testing.assert_allclose(ext.max, v.max(0), rtol=0, atol=sample_tol)
    np.testing.assert_allclose(ext.min, v.min(0), rtol=0, atol=sample_tol)
    for tt, val in ((ext.t_max_s, ext.max), (ext.t_min_s, ext.min)):  # reported times are real
        assert np.all((tt >= 0) & (tt <= traj.tf))
        got = np.array([traj.value(tt[j], derivative)[0, j] for j in range(4)])
        np.testing.assert_allclose(got, val, rtol=0, atol=1e-12 * scale)


def test_extrema_of_constant_and_classical_joints():
    traj = ViaPointTrajectory.build(2.0, [1.0], [0.5, 0.0], [0.5, 1.0], [[0.5, 0.5]], [[0.0, 0.9375]])
    e0 = traj.extrema(0)
    np.testing.assert_allclose([e0.min[0], e0.max[0]], [0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose([e0.min[1], e0.max[1]], [0.0, 1.0], atol=1e-14)
    # the via point sits on the classical curve, so peak speed is 1.875 / tf at t = tf / 2
    e1 = traj.extrema(1)
    np.testing.assert_allclose([e1.max[1], e1.t_max_s[1]], [1.875 / 2.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(traj.multipliers()[1], 0.0, atol=1e-10)


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize("tf, via, field", [
    (0.0, (), "tf_s"), (-1.0, (), "tf_s"), (np.nan, (), "tf_s"), (np.inf, (), "tf_s"),
    (1.0, (0.6, 0.3), "via_times_s[1]"), (1.0, (0.3, 0.3), "via_times_s[1]"),
    (1.0, (0.3, 0.3 + 1e-12), "via_times_s[1]"), (1.0, (1.5,), "via_times_s[0]"),
    (1.0, (0.0,), "via_times_s[0]"), (1.0, (1.0,), "via_times_s[0]"),
    (1.0, (0.2, np.nan), "via_times_s[1]"), (1.0, (-0.1, 0.5), "via_times_s[0]"),
    (1.0, ("a",), "via_times_s"), (1.0, ((0.2, 0.4), (0.5,)), "via_times_s"), ("1", (), "tf_s"),
])
def test_bad_times_raise_input_error(tf, via, field):
    with pytest.raises(InputError) as err:
        MinJerkBasis(tf, via)
    assert err.value.field == field and field in str(err.value)


@pytest.mark.parametrize("change, field", [
    (dict(via_pos=np.zeros((3, 2))), "via_pos.shape"),
    (dict(via_vel=np.zeros((2, 2))), "via_vel.shape"),
    (dict(end_pos=np.zeros(2)), "end_pos.shape"),
    (dict(start_vel=np.zeros(4)), "start_vel.shape"),
    (dict(start_pos=np.zeros((3, 1))), "start_pos.shape"),
    (dict(start_pos=[0.0, np.nan, 0.0]), "start_pos[1]"),
    (dict(end_acc=[0.0, 0.0, np.inf]), "end_acc[2]"),
    (dict(via_vel=[[0, 0, 0], [0, np.nan, 0]]), "via_vel[1, 1]"),
    (dict(via_pos=None), "via_pos.shape"),
])
def test_bad_conditions_raise_input_error(change, field):
    kw = dict(start_pos=np.zeros(3), end_pos=np.ones(3), via_pos=np.zeros((2, 3)),
              via_vel=np.zeros((2, 3)))
    kw.update(change)
    with pytest.raises(InputError) as err:
        ViaPointTrajectory.build(1.0, (0.3, 0.6), **kw)
    assert err.value.field == field, str(err.value)


def test_bad_evaluation_requests_raise_input_error():
    traj = random_case(9, m=1, n=2)
    for t, field in ((traj.tf * 1.01, "t_s[0]"), ([0.1, -0.1], "t_s[1]"), ([np.nan], "t_s[0]")):
        with pytest.raises(InputError) as err:
            traj.basis.maps(t)
        assert err.value.field == field
    for call in (lambda: traj.basis.maps(0.1, 6), lambda: traj.value(0.1, -1),
                 lambda: traj.extrema(3), lambda: traj.value(0.1, 1.0)):
        with pytest.raises(InputError) as err:
            call()
        assert err.value.field == "derivative"
    with pytest.raises(InputError) as err:
        ViaPointTrajectory(traj.basis, np.zeros((2, 9)))
    assert err.value.field == "conditions.shape"
    assert traj.basis.maps(traj.tf * (1 + 1e-13)).shape == (1, 8)  # rounding slack is clipped
