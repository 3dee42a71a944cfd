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
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from formation_ctrl.safe_write import AtomicFile

_TIMEOUT_S = 600.0


def _optimize(source: str, out: str, pass_fds: tuple[int, ...] = ()) -> str | None:
    """Run ``rerun rrd optimize source -o out``; None if it succeeded, else why not."""
    command = [sys.executable, "-m", "rerun_cli", "rrd", "optimize", source, "-o", out]
    env = {**os.environ, "RERUN_APP_ONLY": "true"}
    try:
        done = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                              timeout=_TIMEOUT_S, env=env, check=False,
                              pass_fds=pass_fds)  # fmt: skip
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"{type(error).__name__}: {error}"
    if done.returncode != 0:
        lines = (done.stderr or "").strip().splitlines()
        return f"exit code {done.returncode}: {lines[-1] if lines else ''}"
    return None


def _not_compacted(path: object, reason: str) -> None:
    warnings.warn(f"{path}: not compacted (rerun rrd optimize {reason})", RuntimeWarning,
                  stacklevel=3)  # fmt: skip


def compact_rrd(path: Path) -> bool:
    """Replace the ``.rrd`` at ``path`` by its compacted copy; False (and a warning) if
    Rerun's compactor failed, leaving the file as it was (valid, only less compact)."""
    out = path.with_name(path.name + ".compact")
    reason = _optimize(str(path), str(out))
    if reason is None and out.is_file():
        os.replace(out, path)
        return True
    out.unlink(missing_ok=True)
    _not_compacted(path, reason or "wrote nothing")
    return False


def compacted(file: AtomicFile) -> AtomicFile:
    """The compacted copy of the closed recording in ``file`` as a new unpublished
    :class:`~formation_ctrl.safe_write.AtomicFile` for the same path (``file`` discarded),
    or ``file`` itself, with a warning, if Rerun's compactor failed or wrote an incomplete
    file. Both files are handed to the compactor as open descriptors (``/proc/self/fd``),
    never by a name someone else could replace in the output folder."""
    from formation_ctrl.recording.reader import is_complete
    from formation_ctrl.safe_write import AtomicFile

    out = AtomicFile(file.path, force=file.force)
    fds = tuple(fd for fd in (file.fd, out.fd) if fd is not None)
    reason = _optimize(str(file.writer_path), str(out.writer_path), pass_fds=fds)
    if reason is None and is_complete(out.writer_path):
        file.discard()
        return out
    out.discard()
    _not_compacted(file.path, reason or "wrote an incomplete file")
    return file
