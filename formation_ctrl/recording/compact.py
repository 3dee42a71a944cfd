"""Rewrite a closed ``.rrd`` file with Rerun's own compactor (``rerun rrd optimize``).

The writer sends one chunk per entity per flush (see ``writer``), so a run flushed many
times — a long run, or a live one, which flushes every simulated second so that the viewer
follows — has many small chunks: the Fig. 4 run had 879 where ``rerun rrd stats`` puts the
lower bound at 128, and called the file unoptimised. Compacting the closed file merges them
into the chunks the viewer and ``rerun rrd stats`` expect (measured in docs/recording.md).
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

_TIMEOUT_S = 600.0


def compact_rrd(path: Path) -> bool:
    """Replace the ``.rrd`` at ``path`` by its compacted copy; False (and a warning) if
    Rerun's compactor failed, leaving the file as it was (valid, only less compact)."""
    out = path.with_name(path.name + ".compact")
    command = [sys.executable, "-m", "rerun_cli", "rrd", "optimize", str(path), "-o", str(out)]
    env = {**os.environ, "RERUN_APP_ONLY": "true"}
    try:
        done = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                              timeout=_TIMEOUT_S, env=env, check=False)  # fmt: skip
    except (OSError, subprocess.TimeoutExpired) as error:
        done = None
        reason = f"{type(error).__name__}: {error}"
    if done is not None and done.returncode == 0 and out.is_file():
        os.replace(out, path)
        return True
    if done is not None:
        lines = (done.stderr or "").strip().splitlines()
        reason = f"exit code {done.returncode}: {lines[-1] if lines else ''}"
    out.unlink(missing_ok=True)
    warnings.warn(f"{path}: not compacted (rerun rrd optimize {reason})", RuntimeWarning,
                  stacklevel=2)  # fmt: skip
    return False
