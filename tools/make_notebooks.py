"""Write the notebooks in notebooks/ (without outputs; tests/test_notebooks.py executes them).

Run ``python tools/make_notebooks.py`` after editing the cells here.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

ROOT = Path(__file__).resolve().parents[1]

SETUP = """\
import numpy as np
import matplotlib
matplotlib.use("Agg")
from IPython.display import Markdown, display
from drakevia import experiment_spec, load_model, plan, replan
from drakevia.planning.experiments import paper_row
model = load_model()"""


def _kick_notebook(title: str, intro: str, cases: list[str], air: bool) -> nbformat.NotebookNode:
    cells = [new_markdown_cell(f"# {title}\n\n{intro}"), new_code_cell(SETUP)]
    cells.append(new_code_cell(f"""\
plans = {{name: plan(experiment_spec(name), model) for name in {cases!r}}}
rows = ["| case | d (cm) | V ours (m/s) | V paper (m/s) | time ours (s) | time paper (s) | SIP rounds | max violation |",
        "|---|---|---|---|---|---|---|---|"]
for name, p in plans.items():
    paper = paper_row(name)
    v = ", ".join(f"{{c:.2f}}" for c in p.impact_velocity_m_s)
    vp = ", ".join(f"{{c:.2f}}" for c in paper["reported_V"])
    rows.append(f"| {{name}} | {{p.kick_spec().ball.distance_m * 100:.1f}} | ({{v}}) | ({{vp}}) | "
                f"{{p.solve_time_s:.2f}} | {{paper['reported_time_s']:.1f}} | {{p.sip_rounds}} | "
                f"{{max(p.max_violation.values()):.1e}} |")
display(Markdown("\\n".join(rows)))"""))
    cells.append(new_markdown_cell(
        "Every constraint is re-checked on a 0.1 ms grid (ten times finer than the planner's "
        "verification grid), with the local maxima refined between grid points and the joint limits "
        "from the exact polynomial extrema:"))
    cells.append(new_code_cell("""\
for name, p in plans.items():
    report = p.check(verify_step_s=1e-4)
    print(name, {k: f"{v:.1e}" for k, v in report.items()})
    assert max(report.values()) <= 1e-6"""))
    cells.append(new_markdown_cell(
        "The nearer the ball, the faster the kick (as in the paper):"))
    first, far, near = cases
    cells.append(new_code_cell(f"""\
vx = {{name: p.impact_velocity_m_s[0] for name, p in plans.items()}}
print(vx)
assert vx[{near!r}] > vx[{first!r}] > vx[{far!r}]"""))
    cells.append(new_markdown_cell(
        "The flying toe's path in the x-z plane with the foot posture at impact (Fig. 4), and the "
        "ZMP against its limits (Fig. 5): dash-dot the support sole, dashed the margins."))
    cells.append(new_code_cell(f"""\
from drakevia.viz.figures import toe_path_figure, zmp_figure
toe_path_figure(plans[{first!r}])"""))
    cells.append(new_code_cell(f"zmp_figure(plans[{first!r}])"))
    cells.append(new_markdown_cell(
        "**Does the kick work?** The same plan in Drake's contact simulation (floating robot on a "
        "frictional floor, plan torques as feed-forward plus PD, ball, goal and obstacle): the simulated "
        "toe path and centre of pressure beside the planned toe path and ZMP."))
    cells.append(new_code_cell(f"""\
from drakevia import simulate
import matplotlib.pyplot as plt
p = plans[{first!r}]
trace = {{}}
report = simulate(p, trace=trace)
print({{k: v for k, v in report.summary_row().items() if k not in ("toe_v", "ball_v", "model_v")}})
assert not report.fell and report.cop_inside_sole
fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.5))
toe = np.array(p.samples["toe_position_m"])
a.plot(100 * toe[:, 0], 100 * toe[:, 2], label="planned toe")
sim_toe = trace["toe_p"][trace["t"] <= p.tf]
a.plot(100 * sim_toe[:, 0], 100 * sim_toe[:, 2], "--", label="simulated toe")
a.set_xlabel("x (cm)"); a.set_ylabel("z (cm)"); a.legend(); a.set_title("toe path")
cop = np.array(report.cop["trace"], dtype=float)  # None (foot unloaded) -> nan
b.plot(p.samples["t_s"], 100 * np.array(p.samples["zmp_m"])[:, 0], label="planned ZMP x")
b.plot(cop[:, 0], 100 * cop[:, 1], "--", label="simulated CoP x")
for edge in p.limits["support_sole_m"]["x"]:
    b.axhline(100 * edge, ls="-.", color="r")
b.set_xlabel("time (s)"); b.set_ylabel("x (cm)"); b.legend(); b.set_title("ZMP vs centre of pressure")
fig"""))
    if air:
        cells.append(new_markdown_cell(
            "Over the obstacle into the goal: the simulated ball of each air kick (its lowest point) "
            "against the obstacle, from Drake's contact simulation. A mass point launched at the toe's own "
            "velocity would not clear it; the light ball leaves the foot faster, as the impact model "
            "(restitution and the foot's effective mass) in the simulation report predicts."))
        cells.append(new_code_cell("""\
from drakevia import SceneSpec
scene = SceneSpec()
fig, ax = plt.subplots(figsize=(8, 3))
for name, p in plans.items():
    tr = {}
    rep = simulate(p, scene=scene, trace=tr)
    print(name, rep.ball_outcome, "ball velocity after impact", np.round(rep.ball_velocity_after_impact_m_s, 2),
          "model", np.round(rep.ball_velocity_model_m_s, 2))
    assert rep.ball_outcome == "goal" and not rep.fell
    ax.plot(tr["ball_p"][:, 0], tr["ball_p"][:, 2] - p.ball["radius_m"], label=f"{name}: ball bottom")
c = np.array(p.ball["centre_m"])
ax.add_patch(plt.Rectangle((c[0] + scene.obstacle_distance_m, 0), scene.obstacle_thickness_m,
                           scene.obstacle_height_m, color="grey", label="obstacle"))
ax.axvline(c[0] + scene.goal_distance_m, color="g", ls="--", label="goal line")
ax.set_xlabel("x (m)"); ax.set_ylabel("height (m)"); ax.legend(fontsize=7); ax.set_title("simulated ball")
fig"""))
    return new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                              "language": "python"}})


def _online_cells() -> list:
    """Issue 17: the ball moves +1 cm at 0.3 s of 1-a; the simulated run with on-line re-planning and without."""
    return [new_markdown_cell(
        "## Re-planning in mid-kick (the ball moves)\n\n"
        "In Drake's contact simulation of 1-a the ball moves 1 cm forward at t = 0.3 s. With on-line "
        "re-planning the controller plans the rest of the kick from the state it measures at 0.3 s "
        "(`replan_from_state`: minimum-jerk from q, qdot, qddot through the moved contact point) and "
        "switches to it; without, it plays the original plan."), new_code_cell("""\
import matplotlib.pyplot as plt
from drakevia.sim.online import BallShift
from drakevia.sim.run import simulate
kick = plan(experiment_spec("1-a"), model)
runs = {}
for label, on in (("with on-line re-planning", True), ("without re-planning", False)):
    tr = {}
    rep = simulate(kick, ball_shift=BallShift(0.01, 0.0, 0.3, replan=on), trace=tr)
    runs[label] = (rep, tr)
    o = rep.online
    ms = [round(e["wall_time_s"] * 1e3) for e in o["replans"] if e["replanned"]]
    print(f"{label}: toe {1e3 * o['impact_position_error_m']:.2f} mm from the moved contact point at "
          f"{o['planned_impact_time_s']} s; ball velocity {np.round(rep.ball_velocity_after_impact_m_s, 2)}; "
          f"outcome {rep.ball_outcome}; re-plan wall time {ms} ms")
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
target_x = runs["without re-planning"][0].online["intended_contact_point_m"][0]
for label, (rep, tr) in runs.items():
    near = (tr["t"] > 0.6) & (tr["t"] < 1.0)
    a.plot(tr["t"][near], 1e3 * (tr["toe_p"][near, 0] - target_x), label=label)
    b.plot(tr["t"], tr["ball_p"][:, 0], label=label)
a.axvline(0.8, color="grey", ls=":"); a.axhline(0.0, color="grey", ls=":")
a.set_xlabel("t (s)"); a.set_ylabel("toe x - moved contact point x (mm)"); a.legend(fontsize=7)
b.set_xlabel("t (s)"); b.set_ylabel("ball x (m)"); b.legend(fontsize=7)
with_run, without = runs["with on-line re-planning"][0], runs["without re-planning"][0]
assert with_run.online["impact_position_error_m"] < 2e-3 < without.online["impact_position_error_m"]
fig""")]


def _replan_notebook() -> nbformat.NotebookNode:
    cells = [new_markdown_cell(
        "# Re-planning study (Section 2.3, Eq. 10)\n\n"
        "Kick softer by re-optimising only the via-point velocities (13 variables) and keeping the "
        "via-point angles, against a full re-plan of all 26 via-point parameters from the same start. "
        "Scales from 0.3 to 1.0 of the original impact velocity, for one ground kick (1-a) and one air kick (2-a)."),
        new_code_cell(SETUP), new_code_cell("""\
import time
scales = np.round(np.arange(0.3, 1.01, 0.1), 2)
study = {}
for name in ("1-a", "2-a"):
    original = plan(experiment_spec(name), model)
    rows = []
    for s in scales:
        t0 = time.perf_counter(); part = replan(original, scale=s, model=model); t_part = time.perf_counter() - t0
        # At scale 1 the target is the maximum itself: the full problem's feasible set shrinks to
        # the original optimum (degenerate for the solver), so the baseline stops at 0.9.
        if s < 1.0:
            t0 = time.perf_counter(); full = replan(original, scale=s, model=model, free_angles=True)
            t_full, jerk_full = time.perf_counter() - t0, full.cost
        else:
            t_full, jerk_full = np.nan, np.nan
        assert np.allclose(part.impact_velocity_m_s, s * original.impact_velocity_m_s, atol=1e-6)
        assert np.allclose(part.via_positions_rad, original.via_positions_rad)
        rows.append((s, t_part, t_full, np.linalg.norm(part.impact_velocity_m_s), part.cost, jerk_full))
    study[name] = np.array(rows)
    print(name, "original |V| =", round(float(np.linalg.norm(original.impact_velocity_m_s)), 3), "m/s")"""),
        new_code_cell("""\
lines = ["| case | scale | |V| (m/s) | re-plan, 13 vars (s) | full re-plan, 26 vars (s) | jerk partial | jerk full |",
         "|---|---|---|---|---|---|---|"]
for name, rows in study.items():
    for s, tp, tf_, v, jp, jf in rows:
        lines.append(f"| {name} | {s:.1f} | {v:.3f} | {tp:.3f} | {tf_:.3f} | {jp:.0f} | {jf:.0f} |")
display(Markdown("\\n".join(lines)))"""),
        new_code_cell("""\
import matplotlib.pyplot as plt
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
for name, rows in study.items():
    a.plot(rows[:, 0], rows[:, 1], "o-", label=f"{name}: velocities only (Eq. 10)")
    a.plot(rows[:, 0], rows[:, 2], "s--", label=f"{name}: all of X")
    b.plot(rows[:, 0], rows[:, 3], "o-", label=name)
a.set_xlabel("scale of the impact velocity"); a.set_ylabel("re-plan time (s)"); a.legend(fontsize=7)
b.set_xlabel("scale of the impact velocity"); b.set_ylabel("|V| at impact (m/s)"); b.legend()
fig"""),
        new_code_cell("""\
for name, rows in study.items():
    ok = ~np.isnan(rows[:, 2])
    print(name, "median time, velocities only:", round(float(np.median(rows[:, 1])), 3), "s;",
          "all of X:", round(float(np.median(rows[ok, 2])), 3), "s")
    assert np.all(rows[ok, 5] <= rows[ok, 4] * (1 + 1e-6))  # more freedom, never a rougher motion
    assert np.median(rows[:, 1]) < np.median(rows[ok, 2])  # Eq. 10 re-plans faster"""),
        new_markdown_cell(
            "Re-optimising only the velocities is faster at every scale, as the paper claims; the full "
            "re-plan, with the angles free as well, finds a smoother motion (lower total jerk) for the same "
            "impact velocity, which is the price of keeping the via-point angles."),
        *_online_cells()]
    return new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                              "language": "python"}})


def _capability_notebook() -> nbformat.NotebookNode:
    cells = [new_markdown_cell(
        "# A HOAP-3 capability map\n\n"
        "Where can the robot kick from, and how hard? A sweep plans every case of a grid of ball "
        "positions, for both kick kinds, on Dask (here an embedded cluster of two single-threaded worker "
        "processes), into a resumable SQLite store; each feasible plan is then re-planned at half its impact "
        "velocity (Eq. 10). 5 distances x 5 lateral positions x 2 kinds = 50 plans and 50 re-plans, the size "
        "CI can afford; `examples/hoap3_capability.yaml` is the full map "
        "(`drakevia sweep examples/hoap3_capability.yaml --store hoap3.sqlite`)."),
        new_code_cell("""\
import numpy as np
from IPython.display import Image, Markdown, display
from drakevia.sweep import RunOptions, SweepSpec, load, load_plan, run_sweep, write_maps

sweep = SweepSpec.from_dict({
    # No solver.time_limit_s here: it would make which cases succeed depend on the machine's load.
    "base": {"experiment": "1-a"},
    "axes": {
        "ball.distance_m": {"from": 0.03, "to": 0.07, "num": 5},
        # the kicking toe stands at y = -8.3 cm: from 3 cm outside its line to 1 cm inside, where
        # the ball comes close enough to the support foot for the kick to become infeasible
        "ball.lateral_m": {"from": -0.113, "to": -0.073, "num": 5},
        "impact.kind": {"values": ["ground", "air"],
                        "with": {"impact.foot_angle_deg": [0, 45], "impact.contact_angle_deg": [0, 45]}},
    },
    "replan": {"scale": [0.5]},
    "keep_samples": True,
})
report = run_sweep(sweep, "capability.sqlite", RunOptions(workers=2, progress=False))
print(report.summary())"""),
        new_markdown_cell("Every case is a row; `drakevia.sweep.load` returns them as a pandas DataFrame:"),
        new_code_cell("""\
rows = load("capability.sqlite")
assert len(rows) == 100 and rows["key"].is_unique
rows[["ball.distance_m", "ball.lateral_m", "kind", "stage", "success", "vx", "vz", "objective",
      "solve_time_s", "sip_rounds", "status"]].head(12)"""),
        new_markdown_cell(
            "The maps: the kick's objective (V_x for a ground kick, the flight distance 2 V_x V_z / g for an "
            "air kick) over ball distance and lateral position, infeasible cases hatched; then the plan time."),
        new_code_cell("""\
paths = write_maps("capability.sqlite", "map")
display(Image(filename=str(paths["capability"])))
display(Image(filename=str(paths["plan_time"])))
display(Markdown(paths["summary"].read_text()))"""),
        new_markdown_cell(
            "What the rows must satisfy: the kick's fixed velocity components are zero, every re-plan "
            "reaches exactly half its plan's impact velocity with the via-point angles kept (Eq. 10), and "
            "the best plan re-verifies on a grid five times finer than the planner's."),
        new_code_cell("""\
plans = rows[rows["stage"] == "plan"].set_index("key")
ok = plans[plans["success"]]
assert len(ok) > 0
assert np.all(np.abs(ok["vy"]) < 1e-6)
assert np.all(np.abs(ok.loc[ok["kind"] == "ground", "vz"]) < 1e-6)
for _, rp in rows[(rows["stage"] == "replan") & rows["success"]].iterrows():
    parent = plans.loc[rp["parent"]]
    assert np.allclose([rp["vx"], rp["vy"], rp["vz"]], 0.5 * parent[["vx", "vy", "vz"]].to_numpy(float), atol=1e-6)
    assert np.allclose(load_plan("capability.sqlite", rp["key"]).via_positions_rad,
                       load_plan("capability.sqlite", rp["parent"]).via_positions_rad)
skipped = rows[rows["status"] == "skipped"]
assert set(skipped["parent"]) == set(plans.index[~plans["success"]])  # failed plans are not re-planned
best = ok[ok["kind"] == "ground"]["objective"].idxmax()
report = load_plan("capability.sqlite", best).check(verify_step_s=2e-4)
print("best ground kick", ok.loc[best, ["ball.distance_m", "ball.lateral_m", "vx"]].to_dict(),
      "largest violation on a 0.2 ms grid", f"{max(report.values()):.1e}")
assert max(report.values()) <= 1e-6"""),
        new_markdown_cell(
            "Run it again and nothing is planned: the store already holds every case (a sweep killed part-way "
            "resumes the same way, computing only what is missing)."),
        new_code_cell("""\
again = run_sweep(sweep, "capability.sqlite", RunOptions(workers=2, progress=False))
print(again.summary())
assert again.written == 0 and again.already_done == 100""")]
    return new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                              "language": "python"}})


def main() -> None:
    out = ROOT / "notebooks"
    out.mkdir(exist_ok=True)
    books = {
        "01_ground_kicks.ipynb": _kick_notebook(
            "Kicking a ball on the ground (Table 1: 1-a, 1-b, 1-c)",
            "HOAP-3 kicks a ball resting on the ground, the foot flat at impact, maximising V_x (Eq. 23) "
            "with V_y = V_z = 0.", ["1-a", "1-b", "1-c"], air=False),
        "02_air_kicks.ipynb": _kick_notebook(
            "Kicking a ball into the air over an obstacle (Table 1: 2-a, 2-b, 2-c)",
            "The foot pitched 45 degrees toe-down meets the ball 45 degrees below its equator; the cost "
            "maximises the flight distance 2 V_x V_z / g (Eq. 24) with V_y = 0.", ["2-a", "2-b", "2-c"], air=True),
        "03_replanning_study.ipynb": _replan_notebook(),
        "04_capability_map.ipynb": _capability_notebook(),
    }
    for name, book in books.items():
        nbformat.write(book, out / name)
        print(f"wrote notebooks/{name}")


if __name__ == "__main__":
    main()
