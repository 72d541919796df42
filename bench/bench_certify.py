"""Certificate cost on the twelve plans of Tables 1 and 2 (``drakevia table1 --out DIR``).

For each saved plan: median wall time and median CPU time (process time: what the
certificate costs on a quiet core, since the machine is shared) of ``certify`` (the
constraints are rebuilt once, outside the timing, as plan() has them at hand),
intervals, passes, whether it is proven, and the cost relative to the plan's own solve
time. The load average is printed before and after. Targets: median
<= 50 ms per plan, <= 20 ms per re-plan, never over 0.2 s.
With ``--numpy`` both kernels (BatchDynamics' and the certificate's Taylor-model Newton-Euler pass) are
the numpy ones (``passes.numpy_passes()``); ``--kernel`` also prints the Taylor-model pass's time per call, and the
steps around it that are compiled too, C against numpy, at the sizes a certificate calls them with (K intervals,
the options' degree).
Run: python bench/bench_certify.py DIR [--degree 2] [--initial 64] [--batch 40] [--split 4] [--repeats 5]
[--numpy] [--kernel]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import median_time

from drakevia.certify import CertifyOptions, certify
from drakevia.model.loading import load_model
from drakevia.model.passes import numpy_passes
from drakevia.planning.experiments import is_replan
from drakevia.planning.pipeline import prepare_problem
from drakevia.planning.results import KickPlan


def kernel_times(cons: object, x: object, degree: int) -> None:
    """Per call, C and numpy, on K = 10, 30, 40 of the plan's intervals: inverse_dynamics and the steps around
    it that moved to C (joint_models, cos_sin, trig_combo of the transforms, ranges of the torques)."""
    from drakevia.certify.bound import _initial
    from drakevia.certify.dynamics import inverse_dynamics, trig_combo
    from drakevia.certify.enclosure import _cos_sin, _ranges, joint_models
    from drakevia.model.batch_dynamics import BatchDynamics

    tree = BatchDynamics.of(cons.model).tree  # type: ignore[attr-defined]
    breaks = cons.param.basis.breaks  # type: ignore[attr-defined]
    seg = cons.trajectory(x)._segment_coefficients  # type: ignore[attr-defined]
    t_lo, t_hi = _initial(breaks, 40)
    for kk in (10, 30, 40):
        q, qd, qdd = joint_models(seg, breaks, t_lo[:kk], t_hi[:kk], degree)
        trig = _cos_sin(q)
        xform = trig_combo(*trig, tree.motion_basis)
        tau = inverse_dynamics(tree, trig, qd, qdd)[0]
        steps = {"joint_models": lambda: joint_models(seg, breaks, t_lo[:kk], t_hi[:kk], degree),
                 "cos_sin": lambda: _cos_sin(q), "trig_combo": lambda: trig_combo(*trig, tree.motion_basis),
                 "inverse_dynamics": lambda: inverse_dynamics(tree, xform, qd, qdd),
                 "inverse_dynamics (cos, sin)": lambda: inverse_dynamics(tree, trig, qd, qdd),
                 "ranges": lambda: _ranges(tau)}
        for name, step in steps.items():
            compiled = median_time(step, budget_s=0.3)
            with numpy_passes():
                numpy_s = median_time(step, budget_s=0.3)
            print(f"  {name:27s} D = {degree}, K = {kk:3d}: numpy {1e3 * numpy_s:6.3f} ms, "
                  f"C {1e3 * compiled:6.3f} ms ({numpy_s / compiled:5.1f}x)")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("plans", help="directory of plan JSON files (drakevia table1 --out DIR)")
    parser.add_argument("--degree", type=int, default=CertifyOptions.degree)
    parser.add_argument("--initial", type=int, default=CertifyOptions.initial_intervals)
    parser.add_argument("--batch", type=int, default=CertifyOptions.batch)
    parser.add_argument("--split", type=int, default=CertifyOptions.split)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--numpy", action="store_true", help="both kernels numpy (passes.numpy_passes)")
    parser.add_argument("--kernel", action="store_true", help="also time the Taylor-model pass, C vs numpy")
    args = parser.parse_args()
    with numpy_passes() if args.numpy else contextlib.nullcontext():
        run(args)


def run(args: argparse.Namespace) -> None:
    """The table (see the module docstring)."""
    model = load_model()
    rows, times, cpus = [], {"plan": [], "re-plan": []}, {"plan": [], "re-plan": []}
    print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    print(f"{'case':6s} {'kind':8s} {'wall ms':>8s} {'cpu ms':>7s} {'intervals':>9s} {'passes':>6s} "
          f"{'proven':>6s} {'plan s':>7s} {'ratio':>6s}")
    for path in sorted(Path(args.plans).glob("*.json")):
        kick = KickPlan.load(path)
        cons = prepare_problem(kick.kick_spec(), model).cons
        opt = CertifyOptions(degree=args.degree, initial_intervals=args.initial, batch=args.batch, split=args.split,
                             feasibility=kick.kick_spec().sip.tolerance)
        x = kick.x()
        cert = certify(cons, x, opt)
        wall = median_time(lambda c=cons, x=x, o=opt: certify(c, x, o), repeats=args.repeats)
        cpu = []
        for _ in range(args.repeats):
            t0 = time.process_time()
            certify(cons, x, opt)
            cpu.append(time.process_time() - t0)
        if args.kernel:
            kernel_times(cons, x, args.degree)
        kind = "re-plan" if is_replan(kick.experiment or path.stem) else "plan"
        times[kind].append(wall)
        cpus[kind].append(statistics.median(cpu))
        rows.append(wall)
        print(f"{path.stem:6s} {kind:8s} {1e3 * wall:8.1f} {1e3 * statistics.median(cpu):7.1f} "
              f"{cert.intervals:9d} {cert.rounds:6d} {cert.proven!s:>6s} {kick.solve_time_s:7.2f} "
              f"{wall / kick.solve_time_s:6.1%}")
    for kind, ts in times.items():
        if ts:
            print(f"median per {kind}: wall {1e3 * statistics.median(ts):.1f} ms "
                  f"(max {1e3 * max(ts):.1f} ms), cpu {1e3 * statistics.median(cpus[kind]):.1f} ms "
                  f"(max {1e3 * max(cpus[kind]):.1f} ms)")
    print(f"largest wall: {1e3 * max(rows):.1f} ms")
    print("load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


if __name__ == "__main__":
    main()
