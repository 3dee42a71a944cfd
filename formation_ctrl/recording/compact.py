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
import tempfile
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from formation_ctrl.safe_write import AtomicFile

_TIMEOUT_S = 600.0


def _optimize(source: str, out: str) -> str | None:
    """Run ``rerun rrd optimize source -o out``; None if it succeeded, else why not."""
    command = [sys.executable, "-m", "rerun_cli", "rrd", "optimize", source, "-o", out]
    env = {**os.environ, "RERUN_APP_ONLY": "true"}
    try:
        done = subprocess.run(
            command,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=_TIMEOUT_S,
            env=env,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"{type(error).__name__}: {error}"
    if done.returncode != 0:
        lines = (done.stderr or "").strip().splitlines()
        return f"exit code {done.returncode}: {lines[-1] if lines else ''}"
    return None


def _not_compacted(path: object, reason: str) -> None:
    warnings.warn(
        f"{path}: not compacted (rerun rrd optimize {reason})", RuntimeWarning, stacklevel=3
    )


def _copy(src_fd: int, dst_fd: int) -> None:
    """All of the file open as ``src_fd`` (from its start) to the end of ``dst_fd``."""
    size, offset = os.fstat(src_fd).st_size, 0
    while offset < size:
        sent = os.sendfile(dst_fd, src_fd, offset, size - offset)
        if sent == 0:
            raise OSError(f"sendfile stopped at byte {offset} of {size}")
        offset += sent


def compacted(file: AtomicFile) -> AtomicFile:
    """The compacted copy of the closed recording in ``file`` as a new unpublished
    :class:`~formation_ctrl.safe_write.AtomicFile` for the same path (``file`` discarded),
    or ``file`` itself, with a warning, if Rerun's compactor failed or wrote an incomplete
    file. Rerun's compactor reads and writes by name, so it works on copies in a private
    temporary folder (mode 0700, never in the output folder, where someone else could
    replace a name); the files in the output folder are only ever written through their
    open descriptors."""
    from formation_ctrl.recording.reader import is_complete
    from formation_ctrl.safe_write import AtomicFile

    try:
        with tempfile.TemporaryDirectory(prefix="formation_ctrl-compact-") as private:
            source, target = Path(private) / "run.rrd", Path(private) / "compact.rrd"
            with open(source, "wb") as copy:
                _copy(file.fd, copy.fileno())
            reason = _optimize(str(source), str(target))
            if reason is None and not is_complete(target):
                reason = "wrote an incomplete file"
            if reason is None:
                out = AtomicFile(file.path, force=file.force)
                try:
                    with open(target, "rb") as compact:
                        _copy(compact.fileno(), out.fd)
                except BaseException:
                    out.discard()
                    raise
                file.discard()
                return out
    except OSError as error:
        reason = f"{type(error).__name__}: {error}"
    _not_compacted(file.path, reason)
    return file
