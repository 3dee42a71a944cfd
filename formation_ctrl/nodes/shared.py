"""The shared block of ``--processes`` on Linux x86-64: one anonymous memory file for the
requests and replies of every worker, and futex wake-ups.

Per request round the host writes the method, the flat float64 argument buffer and its
bounds into the block, zeroes the arrivals word, bumps the generation word and wakes every
worker with one ``FUTEX_WAKE`` (one system call for the whole team, where the socket
transport makes one ``sendmsg`` per worker); each worker writes its reply row into the
block, marks its slot done with the generation and then adds one to the arrivals word
with ``FUTEX_WAKE_OP`` (:func:`arrive`): the kernel adds atomically and wakes the host
only for the last of the N, so that the host, asleep in ``FUTEX_WAIT`` on that word, wakes
once per round (not once per reply: on two cores each wake-up of the host is a context
switch away from the workers) and never misses the last reply (a word changed since the
host read it does not sleep).

The block is a ``memfd_create`` file: it has no name in any file system (nothing to
unlink, nothing another user can open), exists only as long as a process holds its file
descriptor or a mapping, and reaches each worker through its private socket pair
(``SCM_RIGHTS``). Only numbers travel through it; nothing is unpickled from it.

x86-64 only: the host and the workers read each other's plain stores without a memory
barrier, which is correct under x86's total store order and not on weaker orderings
(ARM), where :func:`available` is false and the socket transport serves.
"""

from __future__ import annotations

import ctypes
import mmap
import os
import platform
import sys
from dataclasses import dataclass

import numpy as np

_SYS_FUTEX = 202  # x86-64
_FUTEX_WAIT, _FUTEX_WAKE, _FUTEX_WAKE_OP = 0, 1, 5  # shared (no FUTEX_PRIVATE_FLAG)
_WAKE_ALL = 2**31 - 1
_FUTEX_OP_ADD, _FUTEX_OP_CMP_GE = 1, 5  # FUTEX_WAKE_OP's operation and comparison
_OP_ARG_MAX = 2047  # its operands are signed 12-bit numbers

GEN, ARRIVED, METHOD_LENGTH, SPARE = 0, 1, 2, 3
"""Indices of the control words (int32): the request generation (the workers' futex),
the replies arrived in this round (the host's futex), the length of the method name, a
word nobody waits on (the first address :func:`arrive` names)."""
_CONTROL_WORDS = 16
METHOD_BYTES = 64
"""The longest method name a shared request carries (longer ones go by socket)."""

ON_SOCKET = 1
"""A worker's ``status``: its reply (an error, or not a float64 vector that fits) is the
next message on its socket."""
SOCKET_REQUEST = -1
"""The method length that tells the workers to read their request from their socket."""


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def available() -> bool:
    """Whether this platform runs the shared transport (Linux on x86-64 with memfd)."""
    return (
        sys.platform == "linux"
        and platform.machine() in ("x86_64", "AMD64")
        and hasattr(os, "memfd_create")
    )


_libc = ctypes.CDLL(None, use_errno=True) if available() else None


def _futex(address: int, op: int, value: int, timeout: object) -> None:
    """``syscall(SYS_futex, address, op, value, timeout, NULL, 0)``, every integer passed
    as a C long (``syscall`` is variadic: its arguments are read as longs); ``timeout``:
    a pointer to a timespec, or None."""
    long = ctypes.c_long
    _libc.syscall(
        long(_SYS_FUTEX), ctypes.c_void_p(address), long(op), long(value), timeout, None, long(0)
    )


def futex_wake(address: int) -> None:
    """Wake every process waiting on the int32 at ``address``."""
    _futex(address, _FUTEX_WAKE, _WAKE_ALL, None)


def arrive(address: int, spare: int, n: int) -> None:
    """Add one to the int32 at ``address`` atomically and wake whoever waits on it if that
    made it ``n`` (its old value >= n - 1): ``FUTEX_WAKE_OP`` with ``FUTEX_OP_ADD 1`` and
    ``FUTEX_OP_CMP_GE n - 1``, waking nobody at ``spare``. Past 2048 (the operands' 12
    bits) the comparison is with 2047: the waiter is woken by every later arrival too,
    never missed."""
    op = (_FUTEX_OP_ADD << 28) | (_FUTEX_OP_CMP_GE << 24) | (1 << 12) | min(n - 1, _OP_ARG_MAX)
    long = ctypes.c_long
    _libc.syscall(  # (uaddr, op, val, val2 in the timeout's place, uaddr2, val3)
        long(_SYS_FUTEX),
        ctypes.c_void_p(spare),
        long(_FUTEX_WAKE_OP),
        long(0),
        long(1),
        ctypes.c_void_p(address),
        long(op),
    )


def futex_wait(address: int, expected: int, timeout: float | None) -> None:
    """Sleep while the int32 at ``address`` equals ``expected``, at most ``timeout`` [s]
    (None: no limit); returns at once if it differs. Spurious returns are possible: the
    caller re-reads the word."""
    spec = None
    if timeout is not None:
        whole = int(timeout)
        spec = ctypes.byref(_Timespec(whole, int((timeout - whole) * 1e9)))
    _futex(address, _FUTEX_WAIT, expected, spec)


@dataclass(frozen=True)
class Layout:
    """The sizes of a block: ``n`` robots, ``request`` floats of arguments in all,
    ``reply`` floats per robot's reply."""

    n: int
    request: int
    reply: int

    @classmethod
    def for_team(cls, n: int) -> Layout:
        """Room for the runner's messages (:mod:`formation_ctrl.runner.robot_node`): an
        observation of every other robot and 64 obstacles per robot, a 256-float reply;
        a larger request or reply goes by socket. Pages never written are never given
        memory, so the size costs nothing until used."""
        return cls(n, n * (64 + 8 * n + 4 * 64), 256)

    def offsets(self) -> tuple[int, int, int, int, int, int, int]:
        """Byte offsets of control, method, done, status, reply lengths, bounds and the
        request floats (8-aligned; the replies follow them)."""
        control = 0
        method = control + 4 * _CONTROL_WORDS
        done = method + METHOD_BYTES
        status = done + 4 * self.n
        lengths = status + 4 * self.n
        bounds = lengths + 4 * self.n + (-(lengths + 4 * self.n) % 8)
        request = bounds + 8 * (self.n + 1)
        return control, method, done, status, lengths, bounds, request

    @property
    def size(self) -> int:
        return self.offsets()[-1] + 8 * self.request + 8 * self.n * self.reply


class SharedBlock:
    """A mapping of the block, as numpy views: ``control`` (int32), ``method`` (bytes),
    ``done``, ``status``, ``lengths`` (int32 per robot), ``bounds`` (int64, n + 1),
    ``request`` (float64) and ``reply`` (float64, (n, reply)).

    :meth:`create` makes a new one (the host); :meth:`attach` maps one whose file
    descriptor was received (a worker). ``close`` unmaps and closes the descriptor."""

    def __init__(self, fd: int, layout: Layout) -> None:
        self.fd, self.layout = fd, layout
        self._map = mmap.mmap(fd, layout.size, mmap.MAP_SHARED, mmap.PROT_READ | mmap.PROT_WRITE)
        buffer = np.frombuffer(self._map, dtype=np.uint8)
        control, method, done, status, lengths, bounds, request = layout.offsets()
        n = layout.n
        self.control = buffer[control:method].view(np.int32)
        self.method = buffer[method:done]
        self.done = buffer[done:status].view(np.int32)
        self.status = buffer[status:lengths].view(np.int32)
        self.lengths = buffer[lengths : lengths + 4 * n].view(np.int32)
        self.bounds = buffer[bounds:request].view(np.int64)
        end = request + 8 * layout.request
        self.request = buffer[request:end].view(np.float64)
        self.reply = buffer[end:].view(np.float64).reshape(n, layout.reply)
        base = self.control.ctypes.data
        self.gen_address = base + 4 * GEN
        self.arrived_address, self.spare_address = base + 4 * ARRIVED, base + 4 * SPARE

    @classmethod
    def create(cls, layout: Layout) -> SharedBlock:
        fd = os.memfd_create("formation_ctrl-nodes", os.MFD_CLOEXEC)
        try:
            os.ftruncate(fd, layout.size)
            return cls(fd, layout)
        except BaseException:
            os.close(fd)
            raise

    @classmethod
    def attach(cls, fd: int, layout: Layout) -> SharedBlock:
        return cls(fd, layout)

    def method_name(self) -> str | None:
        """The method of the request in the block; None for a request on the socket."""
        length = int(self.control[METHOD_LENGTH])
        if length == SOCKET_REQUEST:
            return None
        return bytes(self.method[:length]).decode()

    def close(self) -> None:
        """Drop the views, unmap, close the descriptor; idempotent."""
        if self._map.closed:
            return
        for name in ("control", "method", "done", "status", "lengths", "bounds", "request"):
            setattr(self, name, None)
        self.reply = None
        self._map.close()
        os.close(self.fd)
