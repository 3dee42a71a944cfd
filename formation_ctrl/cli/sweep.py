"""``formation-ctrl sweep SCENARIO.yaml``: one scenario over seeds and a grid of parameter
values (:mod:`formation_ctrl.sweep`, whose docstring tells the whole command)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from formation_ctrl.errors import ConfigError

DESCRIPTION = "``formation-ctrl sweep``: one scenario over seeds and a grid of parameter values."


def _sweep(args: argparse.Namespace) -> int:
    from formation_ctrl.safe_write import check_output
    from formation_ctrl.sweep import (
        SweepInterrupted,
        columns,
        csv_text,
        format_summary,
        parse_setting,
        plan,
        run_sweep,
        seeds_matter,
        summary,
        write_csv,
    )

    settings = [parse_setting(s) for s in args.set]
    if args.seeds < 1 or args.workers < 1:
        raise ConfigError("--seeds and --workers must be at least 1")
    if args.output is not None:  # before any run: all results would be lost
        check_output(args.output, force=args.force)
    record = None
    if args.record is not None:
        record = Path(args.record)
        if record.exists() and not record.is_dir():
            raise ConfigError(f"{args.record}: --record: not a directory")
        record.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seed_start, args.seed_start + args.seeds))
    jobs = plan(
        Path(args.scenario),
        settings,
        seeds,
        horizon=args.horizon,
        plant=args.plant,
        record=record,
        force=args.force,
    )
    if not seeds_matter(Path(args.scenario), seeds, args.horizon, args.plant):
        print(
            f"formation-ctrl: warning: the seeds change nothing in {args.scenario} (its "
            "headings are given and its sensing has no noise or loss): the "
            f"{len(seeds)} seeds of each combination give identical runs",
            file=sys.stderr,
        )
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="run", desc="sweep", file=sys.stderr)
    code = 0
    try:
        rows = run_sweep(
            jobs,
            args.workers,
            args.ray,
            on_row=None if bar is None else (lambda _row: bar.update(1)),
        )
    except SweepInterrupted as stop:
        rows, code = stop.rows, 130
    finally:
        if bar is not None:
            bar.close()
    if args.output is not None:
        write_csv(rows, Path(args.output), columns(settings), force=args.force)
    else:
        sys.stdout.write(csv_text(rows, columns(settings)))
    out = sys.stderr if args.output is None else sys.stdout
    if rows:
        print(format_summary(summary(rows)), file=out)
    if code:
        print(
            f"formation-ctrl: sweep interrupted: {len(rows)} of {len(jobs)} runs finished",
            file=sys.stderr,
        )
    return code


def add_sweep_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``formation-ctrl sweep``."""
    p = subparsers.add_parser(
        "sweep", help="run a scenario over seeds and parameter values", description=DESCRIPTION
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--seeds", type=int, default=10, help="seeds per combination (10)")
    p.add_argument("--seed-start", type=int, default=0, help="first seed (0)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=V1,V2",
        help="a YAML path and its values, e.g. gains.k0=0.05,0.1 (repeatable)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local processes, or CPUs of a --ray local instance (all cores)",
    )
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run on Ray: a cluster address, 'auto', or 'local' (start one here)",
    )
    p.add_argument("-o", "--output", help="CSV file of the results (default: stdout)")
    p.add_argument("--record", metavar="DIR", help="keep every run's recording in DIR")
    p.add_argument("--horizon", type=float, help="override the horizon [s]")
    p.add_argument(
        "--plant", metavar="KIND", help="override the plant (checked like the file's plant.kind)"
    )
    p.add_argument(
        "--force", action="store_true", help="overwrite an existing -o file and --record recordings"
    )
    p.set_defaults(handler=_sweep)
    return p
