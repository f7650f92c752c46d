"""A whole study end to end with ``--population auto`` against ``--population off``.

Runs ``morl study FILE`` twice on this machine's cores, into two fresh results folders under
``benchmarks/runs/population_study/``, and reports each wall time, the ratio, and whether the
two studies agree: every run's final evaluation, the Pareto front and the indicators.

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/population_study.py
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/population_study.py --steps 30000

``--steps`` shortens every run (the study's own budget otherwise). The CPU time of each study
is the driver's and its workers' user and system time, read from the OS.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "runs" / "population_study"


def run_study(study: dict, mode: str) -> tuple[float, float, Path]:
    """Run ``study`` with ``--population mode`` into a fresh folder: (wall s, CPU s, root)."""
    output = OUT / mode
    if output.exists():
        shutil.rmtree(output)
    output.mkdir(parents=True)
    path = output / "study.yaml"
    path.write_text(yaml.safe_dump({**study, "output": str(output)}, sort_keys=False))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    command = [sys.executable, "-m", "morl.cli", "study", str(path), "--no-progress"]
    subprocess.run([*command, "--population", mode], check=True, cwd=ROOT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, output / study["name"]


def finals(root: Path) -> dict[str, dict]:
    """Each run's final evaluation, by run id."""
    return {
        run.name: json.loads((run / "final_evaluation.json").read_text())
        for run in sorted((root / "runs").iterdir())
        if (run / "done.json").is_file()
    }


def main() -> None:
    """Run both studies and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("study", nargs="?", default=str(ROOT / "studies" / "weights.yaml"))
    parser.add_argument("--steps", type=int, default=None, help="steps per run")
    parser.add_argument(
        "--modes",
        default="auto,off",
        help="which studies to run now; a mode left out is read from its folder of an "
        "earlier run (e.g. --modes auto to re-time auto against an earlier off)",
    )
    args = parser.parse_args()
    study = yaml.safe_load(Path(args.study).read_text())
    if args.steps is not None:
        study["steps"] = args.steps
    print(f"{study['name']}: {os.cpu_count()} cores, steps {study['steps']}", flush=True)
    timings = {}
    modes = args.modes.split(",")
    for mode in ("auto", "off"):
        if mode in modes:
            timings[mode] = run_study(study, mode)
            wall, cpu, _ = timings[mode]
            print(f"--population {mode}: {wall:.0f} s wall, {cpu:.0f} s CPU", flush=True)
        else:
            timings[mode] = (None, None, OUT / mode / study["name"])
    (wall_auto, _, auto_root), (wall_off, _, off_root) = timings["auto"], timings["off"]
    if wall_auto and wall_off:
        print(f"wall time ratio off / auto: {wall_off / wall_auto:.2f}x")
    missing = [root for root in (auto_root, off_root) if not (root / "runs").is_dir()]
    if missing:
        print(f"no comparison: {missing[0]} holds no finished study (run its mode too)")
        return
    auto_finals, off_finals = finals(auto_root), finals(off_root)
    same_runs = auto_finals.keys() == off_finals.keys()
    identical = same_runs and all(auto_finals[k] == off_finals[k] for k in off_finals)
    print(
        f"runs: {len(off_finals)} (off), {len(auto_finals)} (auto); final evaluations "
        f"{'identical' if identical else 'DIFFER'}"
    )
    for name in ("pareto.csv", "indicators.csv"):
        a, b = pd.read_csv(auto_root / name), pd.read_csv(off_root / name)
        print(f"{name}: {'identical' if a.equals(b) else 'DIFFER'}")
        if name == "indicators.csv":
            print(b.to_string(index=False))


if __name__ == "__main__":
    main()
