"""The paper's loop of this tree against another git revision's, in one run (issue 11's A/B).

    python benchmarks/versus_tree.py REV [--horizon 5] [--rounds 5]

``REV`` (a commit, branch or tag of this repository) is unpacked with ``git archive`` into
a temporary directory; then the two trees run ``scenarios/paper_fig4_physical.yaml`` (each
its own copy) alternately, ``--rounds`` times, each run in a fresh process that imports
only its tree (``PYTHONPATH``) and runs a short warm-up first (so that compiling the law is
not timed). What is timed is the CPU time (``time.process_time``, robust on a shared
machine) of the control loop: from the run's first progress call (after tick 0) to its
last, so that building the world and the team is left out. The figures are the median and
the minimum per tree and the ratio of the medians (this tree / REV).

Every timing is on a machine that may be shared: compare ratios taken in the same run,
not absolute times across runs.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, sys, tempfile, time
from pathlib import Path
import formation_ctrl
root = Path(sys.argv[1]).resolve()
assert Path(formation_ctrl.__file__).resolve().is_relative_to(root), formation_ctrl.__file__
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario import load_scenario
scenario = load_scenario(root / "scenarios" / "paper_fig4_physical.yaml")
marks = []
with tempfile.TemporaryDirectory() as tmp:
    run_scenario(scenario.resolve(horizon=0.05), Path(tmp) / "warm.rrd")
    out = run_scenario(scenario.resolve(horizon=float(sys.argv[2])), Path(tmp) / "run.rrd",
                       progress=lambda t: marks.append((time.process_time(), time.perf_counter())))
print(json.dumps({"status": out.status, "ticks": out.ticks, "cpu_s": marks[-1][0] - marks[0][0],
                  "wall_s": marks[-1][1] - marks[0][1]}))
"""
"""One timed run in a fresh process: argv = tree root, horizon [s]; prints one JSON line."""


def unpack(rev: str, into: Path) -> Path:
    """The tree of git revision ``rev`` of this repository, unpacked under ``into``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev],
        capture_output=True,
        check=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into


def timed(tree: Path, horizon: float) -> dict:
    """One loop timing of ``tree``'s paper run (the JSON line of :data:`CHILD`)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(tree), str(horizon)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tree,  # ``-c`` puts the working directory first on sys.path
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"run of {tree} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def summary(runs: list[dict]) -> dict:
    """Median and minimum of the loop CPU and wall times of ``runs``."""
    cpu, wall = [r["cpu_s"] for r in runs], [r["wall_s"] for r in runs]
    return {
        "cpu_median_s": statistics.median(cpu),
        "cpu_min_s": min(cpu),
        "wall_median_s": statistics.median(wall),
        "wall_min_s": min(wall),
        "ticks": runs[0]["ticks"],
        "status": sorted({r["status"] for r in runs}),
        "runs": runs,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("rev", help="the git revision to compare against, e.g. a07bc99")
    p.add_argument("--horizon", type=float, default=5.0, help="simulated time per run [s] (5)")
    p.add_argument("--rounds", type=int, default=5, help="runs per tree, alternated (5)")
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    if args.rounds < 1 or args.horizon <= 0:
        p.error("--rounds must be >= 1 and --horizon > 0")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            other = unpack(args.rev, Path(tmp))
        except subprocess.CalledProcessError as err:
            p.error(f"git archive {args.rev!r}: {err.stderr.decode().strip()}")
        runs: dict[str, list[dict]] = {"this": [], args.rev: []}
        for k in range(args.rounds):
            for label, tree in (("this", ROOT), (args.rev, other)):
                runs[label].append(timed(tree, args.horizon))
                r = runs[label][-1]
                print(
                    f"round {k + 1} {label:>10}: loop CPU {r['cpu_s']:.3f} s, "
                    f"wall {r['wall_s']:.3f} s",
                    flush=True,
                )
    result = {label: summary(r) for label, r in runs.items()}
    ratio = result["this"]["cpu_median_s"] / result[args.rev]["cpu_median_s"]
    result["ratio_cpu_median_this_to_rev"] = ratio
    result["horizon_s"] = args.horizon
    for label in ("this", args.rev):
        s = result[label]
        print(
            f"{label:>10}: loop CPU median {s['cpu_median_s']:.3f} s (min "
            f"{s['cpu_min_s']:.3f}), wall median {s['wall_median_s']:.3f} s, "
            f"{s['ticks']} ticks"
        )
    print(f"this / {args.rev}: {ratio:.3f} (CPU medians)")
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
