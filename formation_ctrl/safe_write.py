"""The one way the CLI writes a file: nothing a user had is lost, nothing is written through
a link, and a file under its final name is always complete.

Every output — recordings, sweep CSVs and ``--record`` folders, ``import-urdf`` model
folders, plot PNGs, ``schema -o`` — goes through :class:`AtomicFile`:

1. :func:`check_output` first, before any expensive work: the folder exists and can be
   written, the name fits the file system, the path is not a directory, and an existing
   file is refused unless ``force``.
2. The content is written to a temporary file created exclusively in the target folder
   (``tempfile.mkstemp``: ``O_CREAT | O_EXCL`` with a random name, so it is never a link
   someone placed there). A writer that needs a path (Rerun) gets ``/proc/self/fd/N``,
   which reopens that very file whatever the folder holds by then (Linux; elsewhere the
   temporary file's random name).
3. ``commit``: fsync, then rename to the final name — without replacing anything unless
   ``force`` (``renameat2(RENAME_NOREPLACE)``, else hard link then unlink; a second run
   that finished later with the same output is refused then), then fsync the folder.
   A failed write (a full disk, a deleted folder) raises and the temporary file is
   removed: a good file under the final name is never replaced by a bad one.

The temporary name is ``.<name>.<pid>.<random>.partial``. A run killed with SIGKILL
leaves it behind; the next :func:`check_output` of the same path removes those of
processes that no longer exist (and belong to this user).
"""

from __future__ import annotations

import ctypes
import errno
import os
import re
import tempfile
from pathlib import Path

from formation_ctrl.errors import ConfigError, FormationCtrlError

_AT_FDCWD = -100
_RENAME_NOREPLACE = 1
_NO_NOREPLACE = (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP)


class OutputError(ConfigError):
    """An output refused before anything is written: no folder, read-only, exists, name
    too long, a directory (exit 2)."""


class WriteError(FormationCtrlError):
    """A write that failed once under way (a full disk, a removed folder); nothing was
    replaced (exit 1, as a run that failed)."""

    exit_code = 1


def _temporary_pattern(path: Path) -> re.Pattern[str]:
    return re.compile(rf"^\.{re.escape(path.name)}\.(\d+)\.[^.]+\.partial$")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporary files a killed writer of ``path`` left (its process is gone
    and the file is this user's); returns those removed."""
    pattern = _temporary_pattern(path)
    removed = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        match = pattern.match(entry.name)
        if match is None or int(match.group(1)) == os.getpid() or _alive(int(match.group(1))):
            continue
        try:
            if entry.stat(follow_symlinks=False).st_uid == os.getuid():
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_output(
    path: str | Path, *, force: bool, suffix: str | None = None, option: str = "-o"
) -> Path:
    """``path`` if it can be written as a file, else OutputError (one line naming it and
    ``option``). ``suffix``: the ending it must have (e.g. ``.rrd``). Also removes stale
    temporaries of ``path`` (see the module docstring)."""
    text = os.fsdecode(path)  # before Path(), which drops a trailing slash
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise OutputError(f"{text}: {option}: expected a path ending in {suffix}")
    if text.endswith(os.sep) or os.path.isdir(path):
        raise OutputError(f"{text}: {option}: is a directory; expected a file name")
    folder = path.parent
    if not folder.is_dir():
        raise OutputError(f"{text}: {option}: directory {os.fsdecode(folder)} does not exist")
    size = len(os.fsencode(path.name))
    if size > _name_max(folder):
        raise OutputError(
            f"{text}: {option}: file name of {size} bytes is too long for the "
            f"file system (at most {_name_max(folder)})"
        )
    remove_stale_temporaries(path)
    if os.path.lexists(path) and not force:
        raise OutputError(f"{text}: exists; pass --force to overwrite it")
    try:
        fd, probe = tempfile.mkstemp(
            dir=folder, prefix=f".{path.name}.{os.getpid()}.", suffix=".partial"
        )
    except OSError as err:
        raise OutputError(
            f"{text}: {option}: cannot write in {os.fsdecode(folder)} ({err.strerror})"
        ) from None
    os.close(fd)
    os.unlink(probe)
    return path


def _renameat2_noreplace(src: Path, dst: Path) -> bool:
    """``renameat2(RENAME_NOREPLACE)``; False where the C library or the file system has
    none; FileExistsError if ``dst`` exists."""
    libc = ctypes.CDLL(None, use_errno=True)
    function = getattr(libc, "renameat2", None)
    if function is None:
        return False
    function.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    if function(_AT_FDCWD, os.fsencode(src), _AT_FDCWD, os.fsencode(dst), _RENAME_NOREPLACE) == 0:
        return True
    code = ctypes.get_errno()
    if code in _NO_NOREPLACE:
        return False
    raise OSError(code, os.strerror(code), os.fsdecode(dst))


def publish(tmp: Path, path: Path, *, force: bool) -> None:
    """Move ``tmp`` to ``path``: replacing an existing file only if ``force``; without it,
    FileExistsError if ``path`` appeared meanwhile (``tmp`` is then left to the caller)."""
    if force:
        os.replace(tmp, path)
    elif not _renameat2_noreplace(tmp, path):
        os.link(tmp, path)  # FileExistsError if it exists; atomic
        os.unlink(tmp)
    try:
        folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(folder)
    except OSError:
        pass
    finally:
        os.close(folder)


class AtomicFile:
    """A file written under a temporary name and published by :meth:`commit` (see the
    module docstring). Use as a context manager: an exception discards it.

    ``fd`` is the open temporary file; ``writer_path`` a path that opens it for a library
    that writes by path."""

    def __init__(self, path: str | Path, *, force: bool) -> None:
        self.path = Path(path)
        self.force = force
        fd, tmp = tempfile.mkstemp(
            dir=self.path.parent, prefix=f".{self.path.name}.{os.getpid()}.", suffix=".partial"
        )
        self.fd: int | None = fd
        self.tmp = Path(tmp)
        umask = os.umask(0o022)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # as open() would create it (mkstemp makes it 0600)
        proc = Path(f"/proc/self/fd/{fd}")
        self.writer_path = proc if proc.exists() else self.tmp

    def _failed(self, err: OSError) -> WriteError:
        self.discard()
        return WriteError(
            f"{os.fsdecode(self.path)}: cannot be written ({err.strerror}); nothing was replaced"
        )

    def write(self, data: bytes) -> None:
        """Write all of ``data``; WriteError (the temporary file removed) if it fails."""
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(self.fd, view) :]
        except OSError as err:
            raise self._failed(err) from None

    def commit(self) -> Path:
        """fsync and publish; OutputError if ``path`` now exists and not ``force``,
        WriteError if the file system fails."""
        try:
            os.fsync(self.fd)
            os.close(self.fd)
            self.fd = None
            publish(self.tmp, self.path, force=self.force)
        except FileExistsError:
            self.discard()
            raise OutputError(
                f"{os.fsdecode(self.path)}: was written by another process "
                "meanwhile; pass --force to overwrite it"
            ) from None
        except OSError as err:
            raise self._failed(err) from None
        except BaseException:
            self.discard()
            raise
        return self.path

    def discard(self) -> None:
        """Close and remove the temporary file (nothing is published)."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        try:
            os.unlink(self.tmp)
        except FileNotFoundError:
            pass

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type: object, exc: BaseException | None, tb: object) -> None:
        if exc is None:
            self.commit()
        else:
            self.discard()


def write_bytes(path: str | Path, data: bytes, *, force: bool) -> Path:
    """Write ``data`` to ``path`` through :class:`AtomicFile`."""
    with AtomicFile(path, force=force) as out:
        out.write(data)
    return Path(path)
