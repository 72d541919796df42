"""The steps around the certificate's compiled passes in C (joint models, cos/sin, trig_combo, ranges,
reciprocal: drakevia.certify._taylor_ne) against numpy's, sound against dense samples, and their buffer checks."""

from __future__ import annotations

import numpy as np
import pytest

from drakevia.certify import taylor_compiled
from drakevia.certify.dynamics import trig_combo
from drakevia.certify.enclosure import joint_models
from drakevia.certify.taylor import ROUND, TM
from drakevia.model.passes import numpy_passes

DEGREES = [0, 1, 2, 3]
SIZES = [1, 7, 40, 200]


def _joints(cons, x, t_lo, t_hi, degree: int) -> tuple[list[TM], list[TM]]:
    """joint_models in C and in numpy."""
    args = (cons.trajectory(x)._segment_coefficients, cons.param.basis.breaks, t_lo, t_hi, degree)
    got = joint_models(*args)
    with numpy_passes():
        ref = joint_models(*args)
    return got, ref


def _wide(rng: np.random.Generator, degree: int, shape: tuple[int, ...], scale: float = 1.0) -> TM:
    """Random models with large remainders (every inflation term matters)."""
    shrink = (0.5 ** np.arange(degree + 1)).reshape((-1,) + (1,) * len(shape))
    return TM(rng.uniform(-scale, scale, (degree + 1, *shape)) * shrink, rng.uniform(0.0, 0.1 * scale, shape))


def _same(got: TM, ref: TM, coef_rtol: float = 1e-15) -> None:
    """Coefficients equal to ``coef_rtol`` of the model's magnitude, remainders to 1e-12 relative (the same
    formulas; only the order of a few float additions may differ)."""
    assert got.c.shape == ref.c.shape and got.r.shape == ref.r.shape
    scale = np.abs(ref.c).sum(0) + np.where(np.isfinite(ref.r), ref.r, 0.0)
    assert np.all(np.abs(got.c - ref.c) <= coef_rtol * scale + 1e-300)
    np.testing.assert_allclose(got.r, ref.r, rtol=1e-12, atol=0.0)
    assert np.all(got.r >= 0)


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("kk", SIZES)
def test_joint_models_equal_numpy(intervals, kernel, cons, ground, degree, kk):
    """Coefficients within 5% of numpy's rounding allowance (the Taylor shift's terms cancel: numpy's einsum
    adds them in another order, a few ulp of the terms' magnitude, which the remainder's 4 ROUND absum
    term is hundreds of times), remainders to 1e-9 relative (their truncated part holds the same few ulp)."""
    rng = np.random.default_rng(10 * degree + kk)
    x = ground.x() + 0.01 * rng.standard_normal(len(ground.x()))
    got, ref = _joints(cons, x, *intervals(cons, kk, rng), degree)
    for a, b in zip(got, ref, strict=True):
        assert a.c.shape == b.c.shape == (degree + 1, kk, cons.n)
        assert np.all(np.abs(a.c - b.c) <= 0.05 * b.r)
        np.testing.assert_allclose(a.r, b.r, rtol=1e-9)


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("kk", SIZES)
def test_trig_models_equal_numpy(intervals, kernel, cons, ground, tree, degree, kk):
    """cos_sin and both bases' trig_combo on the plan's joint models: the same floats."""
    rng = np.random.default_rng(100 + 10 * degree + kk)
    q = _joints(cons, ground.x(), *intervals(cons, kk, rng), degree)[1][0]
    got = taylor_compiled.cos_sin(q)
    ref = q.cos_sin()
    assert got is not None
    for a, b in zip(got, ref, strict=True):
        _same(a, b)
    for basis in (tree.rotation_basis, tree.motion_basis):
        out = trig_combo(*ref, basis)
        with numpy_passes():
            _same(out, trig_combo(*ref, basis))


@pytest.mark.parametrize("degree", DEGREES)
def test_trig_models_equal_numpy_on_wide_random_models(kernel, tree, degree):
    rng = np.random.default_rng(degree)
    q = _wide(rng, degree, (9, tree.n), 3.0)
    cos, sin = taylor_compiled.cos_sin(q)
    ref = q.cos_sin()
    _same(cos, ref[0])
    _same(sin, ref[1])
    with numpy_passes():
        want = trig_combo(*ref, tree.motion_basis)
    _same(taylor_compiled.trig_combo(cos, sin, tree.motion_basis), want)


def _special(rng: np.random.Generator, degree: int) -> TM:
    """Wide models plus the ranges' cases: a3 = 0, a2 = 0, a1 = a2 = a3 = 0, infinite and NaN remainders."""
    m = _wide(rng, degree, (300,))
    if degree >= 1:
        m.c[1:, :20] = 0.0
    if degree >= 2:
        m.c[2, 20:40] = 0.0
    if degree == 3:
        m.c[3, 40:60] = 0.0
        m.c[2, 50:60] = 0.0
    m.r[60], m.r[61] = np.inf, np.nan
    return m


@pytest.mark.parametrize("degree", DEGREES)
def test_ranges_and_reciprocal_equal_numpy(kernel, degree):
    """TM.ranges (the cubic's stationary points, the quadratic's vertex, nan_to_num's pad) and TM.reciprocal
    (where g may reach 0: r = inf) of 300 random models, also with the leading axes (30, 10)."""
    rng = np.random.default_rng(7 + degree)
    m = _special(rng, degree)
    for a, b in zip(taylor_compiled.ranges(m), m.ranges(), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-15, atol=1e-300)
    grid = TM(m.c.reshape(degree + 1, 30, 10), m.r.reshape(30, 10))
    lo, hi, pad = taylor_compiled.ranges(grid)
    assert lo.shape == (30, 10) and np.allclose(hi.ravel(), m.ranges()[1], rtol=1e-15)
    g = TM(m.c.copy(), m.r)
    g.c[0] += np.where(np.arange(300) % 3 == 0, 0.2, 2.5)  # some may reach 0, most not
    got, ref = taylor_compiled.reciprocal(g), g.reciprocal()
    assert np.isinf(ref.r).any() and np.isfinite(ref.r).any()
    assert np.array_equal(np.isinf(got.r), np.isinf(ref.r))
    fin = np.isfinite(ref.r)
    _same(TM(got.c[:, fin], got.r[fin]), TM(ref.c[:, fin], ref.r[fin]), 1e-14)


def _samples(cons, x, t_lo, t_hi, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """50 times in each interval (both ends among them), their tau, and q, qdot, qddot (3, K, 50, n) there."""
    u = np.concatenate([[0.0, 1.0], rng.random(48)])
    ts = (t_lo[:, None] + u * (t_hi - t_lo)[:, None]).ravel()
    traj = cons.trajectory(x)
    vals = np.stack([traj.value(ts, d).reshape(len(t_lo), len(u), -1) for d in range(3)])
    return u, 2 * u - 1, vals


def _holds(m: TM, values: np.ndarray) -> bool:
    lo, hi = m.bounds()
    return bool(np.all(values >= lo[:, None]) and np.all(values <= hi[:, None]))


@pytest.mark.parametrize("degree", DEGREES)
def test_compiled_models_hold_the_trajectory(intervals, kernel, cons, ground, tree, degree):
    """At 50 times in each of 60 random intervals: q, qdot, qddot inside the C joint models, cos q and sin q
    inside the C cos_sin models, and each body's rotation (cos q b0 + sin q b1 + b2) inside C trig_combo's."""
    rng = np.random.default_rng(20 + degree)
    t_lo, t_hi = intervals(cons, 60, rng)
    models = _joints(cons, ground.x(), t_lo, t_hi, degree)[0]
    _, _, vals = _samples(cons, ground.x(), t_lo, t_hi, rng)
    for m, v in zip(models, vals, strict=True):
        assert _holds(m, v)
    cos, sin = taylor_compiled.cos_sin(models[0])
    assert _holds(cos, np.cos(vals[0])) and _holds(sin, np.sin(vals[0]))
    rel = taylor_compiled.trig_combo(cos, sin, tree.rotation_basis)
    b = tree.rotation_basis
    exact = (np.cos(vals[0])[..., None, None] * b[:, 0] + np.sin(vals[0])[..., None, None] * b[:, 1] + b[:, 2])
    lo, hi = rel.bounds()
    assert np.all(exact >= lo[:, None]) and np.all(exact <= hi[:, None])


@pytest.mark.parametrize("degree", DEGREES)
def test_compiled_ranges_and_reciprocal_hold_dense_samples(kernel, degree):
    """Random polynomials (r = 0) sampled at 201 tau in [-1, 1]: inside [lo - pad, hi + pad], the sampled
    extremes within pad plus the sampling gap of [lo, hi]; 1/g inside the C reciprocal's bounds."""
    rng = np.random.default_rng(30 + degree)
    m = TM(rng.uniform(-1, 1, (degree + 1, 400)), np.zeros(400))
    tau = np.linspace(-1.0, 1.0, 201)
    vals = sum(m.c[z][:, None] * tau ** z for z in range(degree + 1))
    lo, hi, pad = taylor_compiled.ranges(m)
    assert np.all(vals >= (lo - pad)[:, None]) and np.all(vals <= (hi + pad)[:, None])
    gap = 0.01 * np.abs(m.c).sum(0) * max(degree, 1) ** 2
    assert np.all(vals.max(1) >= hi - pad - gap) and np.all(vals.min(1) <= lo + pad + gap)
    g = TM(m.c.copy(), m.r)
    g.c[0] += 2.0 + np.abs(m.c[1:]).sum(0)  # g >= 2 > 0
    inv = taylor_compiled.reciprocal(g)
    gv = vals + (g.c[0] - m.c[0])[:, None]
    assert np.all(np.isfinite(inv.r)) and _holds(inv, 1.0 / gv)


def test_degree_above_the_compiled_one_falls_back_to_numpy(kernel, cons, ground):
    q = TM(np.zeros((5, 2, 3)), np.zeros((2, 3)))
    assert taylor_compiled.cos_sin(q) is None and taylor_compiled.ranges(q) is None
    assert taylor_compiled.reciprocal(q) is None
    basis = np.zeros((3, 3, 2, 2))
    assert taylor_compiled.trig_combo(q, q, basis) is None
    assert trig_combo(q, q, basis).degree == 4
    t = np.array([0.1, 0.2])
    seg, breaks = cons.trajectory(ground.x())._segment_coefficients, cons.param.basis.breaks
    assert taylor_compiled.joint_models(seg, breaks, t, t + 0.01, 4) is None
    assert joint_models(seg, breaks, t, t + 0.01, 4)[0].degree == 4


def _check_names(fn, args: list, first: int, names: list[str]) -> None:
    """Each buffer argument (from ``first`` on) replaced by one of a wrong size: ValueError naming it."""
    assert fn(*args) is None
    for i, name in enumerate(names):
        bad = list(args)
        bad[first + i] = np.zeros(args[first + i].size + 1)
        with pytest.raises(ValueError, match=rf"^{name}: .*expected"):
            fn(*bad)
    bad = list(args)
    bad[first] = args[first].astype(np.float32)
    with pytest.raises(ValueError, match=rf"^{names[0]}: "):
        fn(*bad)
    bad = list(args)
    bad[-1] = args[-1].copy()
    bad[-1].flags.writeable = False
    with pytest.raises(ValueError, match=rf"^{names[-1]}: expected a C-contiguous writable"):
        fn(*bad)


def test_raw_entry_points_check_their_buffers(kernel):
    """Wrong size, dtype or a read-only output: ValueError naming the buffer; a degree above 3: ValueError."""
    rng = np.random.default_rng(0)
    kk, n, s, d, c = 3, 4, 2, 2, 3
    jm = [kk, n, s, d, rng.random((s, n, 6)), np.array([0.0, 0.5, 1.0]), np.full(kk, 0.1), np.full(kk, 0.2)]
    jm += [np.empty(shape) for _ in range(3) for shape in ((c, kk, n), (kk, n))]
    _check_names(kernel.joint_models, jm, 4, ["seg_coef", "breaks", "t_lo", "t_hi", "q_c", "q_r", "qd_c", "qd_r",
                                              "qdd_c", "qdd_r"])
    m = 5
    cs = [m, d, rng.random((c, m)), rng.random(m), *(np.empty(shape) for _ in range(2) for shape in ((c, m), (m,)))]
    _check_names(kernel.cos_sin, cs, 2, ["q_c", "q_r", "cos_c", "cos_r", "sin_c", "sin_r"])
    tc = [kk, n, 9, d, rng.random((n, 3, 9)), *(rng.random(shape) for _ in range(2) for shape in ((c, kk, n), (kk, n))),
          np.empty((c, kk, n, 9)), np.empty((kk, n, 9))]
    _check_names(kernel.trig_combo, tc, 4, ["basis", "cos_c", "cos_r", "sin_c", "sin_r", "out_c", "out_r"])
    rg = [m, d, rng.random((c, m)), rng.random(m), np.empty(m), np.empty(m), np.empty(m)]
    _check_names(kernel.ranges, rg, 2, ["c", "r", "lo", "hi", "pad"])
    rc = [m, d, rng.random((c, m)), rng.random(m), np.empty((c, m)), np.empty(m)]
    _check_names(kernel.reciprocal, rc, 2, ["c", "r", "out_c", "out_r"])
    for fn, args in ((kernel.cos_sin, cs), (kernel.ranges, rg), (kernel.reciprocal, rc)):
        with pytest.raises(ValueError, match="D = 4"):
            fn(*([m, 4] + args[2:]))
    with pytest.raises(ValueError, match="S = 0"):
        kernel.joint_models(*([kk, n, 0, d] + jm[4:]))
    assert ROUND == kernel.ROUND
