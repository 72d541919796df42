"""The shipped robots' example kicks (drakevia.robots.example_kick): plan, verify, simulate; one table.

    PYTHONPATH=. python bench/robots.py [g1,talos,icub]

Per kick: its limits that differ from the defaults (torque fraction, ZMP margin,
torsion coefficient mu_t), V (m/s), plan wall time, the largest violation on the
1 ms grid, the largest |qdot| / URDF velocity limit (held by limits.joint_velocity)
and |n_z| / f_z of the floor wrench about the ZMP (the torsional friction the
support sole needs, m), then the simulation: fall, support slip, ball outcome.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> None:
    from drakevia.model.loading import load_model
    from drakevia.planning.pipeline import plan
    from drakevia.robots import example_kick
    from drakevia.sim.run import simulate

    names = sys.argv[1].split(",") if len(sys.argv) > 1 else ["g1", "talos", "icub"]
    print("| robot | kick | torque frac, ZMP margin, mu_t | V (m/s) | plan (s) | 1 ms check | qdot/limit | n_z/f_z (m) "
          "| fell | slip (mm) | ball |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        model = load_model(name)
        for kind in ("ground", "air"):
            spec = example_kick(name, kind)
            start = time.perf_counter()
            result = plan(spec, model)
            wall = time.perf_counter() - start
            check = max(result.check(verify_step_s=1e-3, model=model).values())
            s = result.samples
            q, v, a = (np.asarray(s[k]) for k in ("q_rad", "qd_rad_s", "qdd_rad_s2"))
            dyn = model.inverse_dynamics(q, v, a)
            zmp, f, n = dyn.zmp_m, dyn.wrench[:, 3:], dyn.wrench[:, :3]
            yaw = np.abs(n[:, 2] - (zmp[:, 0] * f[:, 1] - zmp[:, 1] * f[:, 0])) / f[:, 2]
            speed = np.max(np.abs(v) / model.velocity_limits_rad_s)
            report = simulate(result)
            row = report.summary_row()
            vv = result.impact_velocity_m_s
            mu_t = spec.limits.torsion_coefficient_m
            print(f"| {name} | {kind} | {spec.limits.torque_fraction:g}, {spec.limits.zmp_margin_m:g}, "
                  f"{'-' if mu_t is None else f'{mu_t:g}'} | "
                  f"({vv[0]:.2f}, {vv[1]:.2f}, {vv[2]:.2f}) | {wall:.1f} | {check:.1e} | {speed:.2f} | "
                  f"{yaw.max():.3f} | {row['fell']} | {row['slip_mm']:.1f} | {row['outcome']} |", flush=True)


if __name__ == "__main__":
    main()
