"""The swing clearance's ramps (``drakevia.planning.clearance``) and their certificate models.

The relief is checked against its definition (c at the anchors, 0 away from the ramps, C3
joins), and the certificate's Taylor models of it against dense samples on random intervals
that include the impact ramps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from drakevia.planning.clearance import relief, relief_ramps, septic_relief
from drakevia.planning.spec import LimitsSpec

C, TF, T_VIA = 0.005, 1.5, 0.8


@pytest.mark.parametrize("at_impact", [0.0, 0.001])
def test_relief_is_the_clearance_at_the_floor_and_the_impact_and_zero_between(at_impact):
    """The rows read height + relief >= C: the relief is C on the rests (the floor), C - at_impact at
    t_via (the sole at least ``impact_clearance_m`` above the floor there), 0 between the ramps."""
    limits = LimitsSpec(foot_clearance_m=C, clearance_rest_s=0.1, clearance_ramp_s=0.2, impact_clearance_s=0.06,
                        impact_clearance_m=at_impact)
    ramps = relief_ramps(limits, TF, T_VIA)
    d = C - at_impact
    assert sorted(ramps) == sorted([(0.1, 1.0, 0.2, 0.1, C), (TF - 0.1, -1.0, 0.2, 0.1, C),
                                    (T_VIA, -1.0, 0.06, 0.0, d), (T_VIA, 1.0, 0.06, 0.0, d)])
    t = np.array([0.0, 0.05, 0.1, TF, TF - 0.07, T_VIA, 0.3, 0.5, T_VIA - 0.06, T_VIA + 0.06, 1.0, TF - 0.3])
    np.testing.assert_allclose(relief(ramps, t), [C, C, C, C, C, d, 0, 0, 0, 0, 0, 0], atol=1e-15)
    # half-way up a ramp the smoothstep is 1/2
    np.testing.assert_allclose(relief(ramps, np.array([0.2, TF - 0.2])), C / 2)
    np.testing.assert_allclose(relief(ramps, np.array([T_VIA - 0.03, T_VIA + 0.03])), d / 2)
    assert relief_ramps(LimitsSpec(foot_clearance_m=C, impact_clearance_m=C), TF, T_VIA) == ramps[:2]


def test_relief_joins_are_c3():
    """At every ramp's ends the relief differs from its neighbour's value by O(delta^4) on both
    sides (1 - S(u) = 35 (1 - u)^4 + ... at u = 1, S(u) = 35 u^4 + ... at 0): C3 joins."""
    limits = LimitsSpec(foot_clearance_m=C, clearance_ramp_s=0.2, impact_clearance_s=0.06)
    ramps = relief_ramps(limits, TF, T_VIA)
    for anchor, direction, length, _, depth in ramps:
        for delta in (1e-3, 1e-2):
            bound = 35.5 * depth * (delta / length) ** 4
            end = anchor + direction * length  # the relief goes to 0
            assert np.all(relief(ramps, np.array([end - delta, end + delta])) <= bound)
            near = anchor + direction * delta  # the relief leaves its depth
            assert depth - relief(ramps, np.array([near]))[0] <= bound
    u = np.linspace(0.0, 1.0, 101)
    assert np.all(np.diff(septic_relief(C, u)) <= 0)  # monotone between its ends


def test_impact_ramps_never_overlap_the_end_ramps():
    wide = LimitsSpec(foot_clearance_m=C, clearance_ramp_s=0.5, impact_clearance_s=0.5, clearance_rest_s=0.3)
    ramps = relief_ramps(wide, TF, T_VIA)
    spans = sorted(sorted((a - d * rest, a + d * w)) for a, d, w, rest, _ in ramps)
    assert all(hi <= lo2 + 1e-12 for (_, hi), (lo2, _) in zip(spans, spans[1:]))
    assert relief_ramps(LimitsSpec(foot_clearance_m=C, impact_clearance_s=0.0, clearance_rest_s=0.0), TF,
                        T_VIA) == [(0.0, 1.0, 0.2, 0.0, C), (TF, -1.0, 0.2, 0.0, C)]
    assert relief_ramps(LimitsSpec(foot_clearance_m=0.0), TF, T_VIA) == []
    assert len(relief_ramps(LimitsSpec(foot_clearance_m=C), TF, 0.1)) == 2  # inside the lift-off ramp


@dataclass
class _Cons:
    """What the certificate's relief models read of a GridConstraints."""

    limits: LimitsSpec
    tf: float = TF
    param: object = field(default=None)

    def relief_ramps(self):
        return relief_ramps(self.limits, self.tf, T_VIA)

    def height_relief(self, t):
        return relief(self.relief_ramps(), t)


@pytest.mark.parametrize("impact_s", [0.06, 0.0])
def test_certificate_models_enclose_the_relief(impact_s):
    from drakevia.certify.enclosure import relief_breaks, relief_models

    cons = _Cons(LimitsSpec(foot_clearance_m=C, clearance_ramp_s=0.2, impact_clearance_s=impact_s))
    assert cons.limits.clearance_rest_s > 0  # the rests' constant pieces are enclosed too
    breaks = np.union1d([0.0, T_VIA, TF], relief_breaks(cons))
    assert (T_VIA - impact_s in breaks) and (T_VIA + impact_s in breaks)
    rng = np.random.default_rng(5)
    edges = np.unique(np.concatenate([breaks, rng.uniform(0, TF, 300)]))
    t_lo, t_hi = edges[:-1], edges[1:]
    for degree in (2, 4):
        tm = relief_models(cons, t_lo, t_hi, degree)
        assert tm is not None
        tau = np.linspace(-1.0, 1.0, 41)
        ts = 0.5 * (t_lo + t_hi)[:, None] + 0.5 * (t_hi - t_lo)[:, None] * tau[None]
        exact = cons.height_relief(ts.ravel()).reshape(ts.shape)
        model = sum(tm.c[k][:, None] * tau[None] ** k for k in range(degree + 1))
        assert np.all(np.abs(exact - model) <= tm.r[:, None] * (1 + 1e-9) + 1e-15)
        small = (t_hi - t_lo) < 2e-3  # the certificate's intervals: tight, the truncated terms of a septic
        assert small.sum() > 50 and np.max(tm.r[small]) < 1e-4 * C
