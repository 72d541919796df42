"""The swing foot's clearance above the floor: where it holds, and how it ramps.

The foot-height rows read height + relief(t) >= c (``limits.foot_clearance_m``). The
relief is c where the sole may touch the floor and 0 where the full clearance holds,
blended by C3 septic smoothsteps c (1 - S(u)), S(u) = u^4 (35 - 84 u + 70 u^2 - 20 u^3):

* lift-off and touch-down: the sole stands on the floor at t = 0 and tf, and may stay
  on it (height >= 0) for ``limits.clearance_rest_s`` after 0 and before tf; then the
  clearance rises over ``limits.clearance_ramp_s`` (and falls over it before the last
  rest). The rest is what a min-jerk kick from rest needs: its toe stays on the floor
  while the heel rises (a toe-off; at the end, a toe-first landing). Measured on 2-a:
  any clearance above 0 right after t = 0 (even 0.03 mm at 0.05 s, a 0.4 s ramp) made
  the program infeasible (SNOPT: the toe and front corner rows at 0.05-0.1 s and near
  tf), with a 0.1 s rest it plans at 97% of its no-clearance optimum.
* the impact (``limits.impact_clearance_s``): the ball, not the floor, sets the foot's
  height at t_via. A ball lying on the floor met 45 deg below its equator by the top
  face of HOAP-3's 12 mm sole puts the foot's front edge 1.8 mm above the floor, and an
  air kick's foot rises into the ball, so it comes from lower still: the clearance
  falls to ``limits.impact_clearance_m`` (default 1 mm) at t_via and rises again. Not to 0:
  a plan that lets the sole come down to the floor itself just before the impact strikes
  it in simulation (Drake, 1 ms step: 2-a 10 N, 2-c 61 N at 0.787 s, with the real foot).

The ramps must fit the motion as given (``check_clock``, before any planning): both rests at most
tf / 4, each end's rest and ramp at most tf / 2, the impact window inside the swing between them, and
an impact clearance no higher than the swing's. A spec that asks more is refused with what fits:
the ramps used to be shortened silently (a 50 s ramp in a 1.5 s kick planned with 0.65 s ramps, a
10 mm impact clearance with 5 mm), so the plan's spec said what was not enforced.

Each ramp is (anchor t_a, direction +-1, length L, rest P, depth D): on the ramp's side of t_a
and within L of it, u = direction (t - t_a) / L and the relief is D (1 - S(u)); within P on the
other side, the relief is D (the rest). D is c at lift-off and touch-down, and c minus the
impact clearance at the impact. Ramps never overlap (the impact's are shortened), so on every piece between
their ends the relief is one polynomial in t (degree 7, or the constant c), which is what
the certificate encloses (``drakevia.certify.enclosure.relief_models``).
"""

from __future__ import annotations

import numpy as np

from drakevia.errors import InputError
from drakevia.planning.spec import KickSpec, LimitsSpec

__all__ = ["Ramp", "check_clock", "relief", "relief_ramps", "septic_relief"]

#: (anchor s, direction +-1, length s, rest s, depth m).
Ramp = tuple[float, float, float, float, float]


def relief_ramps(limits: LimitsSpec, tf: float, t_via: float | None) -> list[Ramp]:
    """The ramps of the clearance rows (none without a clearance); ``t_via`` None: no impact ramps."""
    c = limits.foot_clearance_m
    if c == 0.0:
        return []
    rest = min(limits.clearance_rest_s, 0.25 * tf)
    ramp = min(limits.clearance_ramp_s, 0.5 * tf - rest)
    ramps = [(rest, 1.0, ramp, rest, c), (tf - rest, -1.0, ramp, rest, c)]
    depth = c - min(c, limits.impact_clearance_m)
    if limits.impact_clearance_s > 0.0 and depth > 0.0 and t_via is not None and np.isfinite(t_via):
        width = min(limits.impact_clearance_s, t_via - rest - ramp, tf - rest - ramp - t_via)
        if width > 0.0:
            ramps += [(t_via, -1.0, width, 0.0, depth), (t_via, 1.0, width, 0.0, depth)]
    return ramps


def check_clock(spec: KickSpec) -> None:
    """Refuse clearance times that do not fit the spec's motion (module docstring): InputError naming
    the field, its value and the most that fits. No swing clearance (``foot_clearance_m`` 0): no ramps."""
    limits, tf = spec.limits, spec.tf_s
    if limits.foot_clearance_m == 0.0:
        return
    rest, ramp = limits.clearance_rest_s, limits.clearance_ramp_s
    if rest > 0.25 * tf:
        raise InputError("limits.clearance_rest_s", rest, f"a rest of at most tf_s / 4 = {0.25 * tf:g} s "
                         "(one after lift-off and one before touch-down, each with its ramp)")
    if rest + ramp > 0.5 * tf:
        raise InputError("limits.clearance_ramp_s", ramp,
                         f"a ramp of at most tf_s / 2 - limits.clearance_rest_s = {0.5 * tf - rest:g} s "
                         "(lift-off and touch-down each take the rest and the ramp)")
    window = limits.impact_clearance_s
    if window == 0.0 or limits.impact_clearance_m == limits.foot_clearance_m:
        return
    t_via = spec.via_times_s[spec.impact_index]
    room = min(t_via - rest - ramp, tf - rest - ramp - t_via)
    if window > room + 1e-12:
        ends = f"lift-off (until {rest + ramp:g} s) or touch-down (from {tf - rest - ramp:g} s)"
        raise InputError("limits.impact_clearance_s", window,
                         f"an impact window of at most {room:g} s (it must not overlap {ends}; the impact is "
                         f"at t_via = {t_via:g} s)" if room > 0.0 else
                         f"0: the impact at t_via = {t_via:g} s falls within {ends}, where no window fits")


def septic_relief(c: float, u: np.ndarray) -> np.ndarray:
    """The relief c (1 - S(u)) for u in [0, 1]."""
    return c * (1.0 - u ** 4 * (35.0 - 84.0 * u + 70.0 * u ** 2 - 20.0 * u ** 3))


def relief(ramps: list[Ramp], t: np.ndarray) -> np.ndarray:
    """(K,) the relief D (1 - S(u)) of the ramp that covers each t, D on a rest, 0 elsewhere (D the
    ramp's depth)."""
    t = np.asarray(t, float)
    out = np.zeros(len(t))
    for anchor, direction, length, rest, depth in ramps:
        u = direction * (t - anchor) / length
        inside = (u >= 0.0) & (u < 1.0)
        resting = (u < 0.0) & (direction * (t - anchor) >= -rest - 1e-12)  # (rounding at t = 0, tf)
        ramp = np.where(inside, septic_relief(depth, np.clip(u, 0.0, 1.0)), np.where(resting, depth, 0.0))
        out = np.maximum(out, ramp)
    return out
