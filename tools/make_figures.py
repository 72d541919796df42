"""Regenerate the README's pictures under docs/figures/.

    python tools/make_figures.py --store hoap3.sqlite   # maps of an existing sweep store
    python tools/make_figures.py                        # runs examples/hoap3_capability.yaml first

Writes docs/figures/capability.png and plan_time.png (the sweep's maps),
toe_path.png and zmp.png (experiment 1-a, planned here) and meshcat.png (a
headless-chromium screenshot of 1-a's self-contained Meshcat animation, the ball in flight).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "figures"


def sweep_maps(store: Path | None, out: Path) -> None:
    from drakevia.sweep import RunOptions, SweepSpec, run_sweep, write_maps

    with tempfile.TemporaryDirectory() as tmp:
        if store is None:
            store = Path(tmp) / "hoap3.sqlite"
            run_sweep(SweepSpec.load(ROOT / "examples" / "hoap3_capability.yaml"), store, RunOptions())
        paths = write_maps(store, tmp)
        for name in ("capability", "plan_time"):
            shutil.copy(paths[name], out / f"{name}.png")
            print(f"wrote {out / f'{name}.png'}")


def kick_figures(out: Path) -> None:
    from drakevia import experiment_spec, plan
    from drakevia.viz.figures import toe_path_figure, zmp_figure
    from drakevia.viz.playback import export_html

    kick = plan(experiment_spec("1-a"))
    for name, fig in (("toe_path", toe_path_figure(kick)), ("zmp", zmp_figure(kick))):
        fig.savefig(out / f"{name}.png", dpi=100)
        print(f"wrote {out / f'{name}.png'}")
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(chromium).is_file():
        print("chromium is missing (apt-get install -y chromium): no meshcat.png")
        return
    with tempfile.TemporaryDirectory() as tmp:
        html = export_html(kick, Path(tmp) / "kick.html")
        shot = out / "meshcat.png"
        # The recording plays from t = 0 on load; 5.8 s of virtual time shows the ball in flight to the goal.
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={Path(tmp) / 'profile'}", f"--screenshot={shot}", "--window-size=900,600",
                        "--virtual-time-budget=5800", html.resolve().as_uri()],
                       check=True, capture_output=True, timeout=180)
        print(f"wrote {shot}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", help="a sweep store to map (default: run the shipped example first)")
    parser.add_argument("--skip-kick", action="store_true", help="only the maps")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    sweep_maps(Path(args.store) if args.store else None, OUT)
    if not args.skip_kick:
        kick_figures(OUT)


if __name__ == "__main__":
    main()
