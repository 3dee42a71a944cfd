"""Watching a run while it runs: Rerun's ``--spawn``, ``--connect [ADDR]`` and ``--serve``
(``rr.script_add_args``), as ``formation-ctrl run --spawn | --connect [ADDR] | --serve-web``.

The run's one ``RecordingStream`` gets two sinks (``set_sinks``): the ``.rrd`` file and a
``GrpcSink`` to a viewer's gRPC server. ``spawn`` starts a native viewer (or uses the one
already listening on the port, as ``rr.spawn`` does) and leaves it open after the run;
``connect`` streams to a viewer or ``rerun --serve-grpc`` that is already listening;
``serve_web`` starts ``rerun --serve-web`` (a gRPC server that keeps every message for
late viewers, and the web viewer over HTTP), prints the URL to open, and keeps serving
after the run until Ctrl-C. Whatever this module starts listens on ``bind``, 127.0.0.1
unless the user asks for another address. See docs/recording.md, "Watching a run live".
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Literal
from urllib.parse import quote, urlsplit

from formation_ctrl.errors import ConfigError
from formation_ctrl.signals import noted

DEFAULT_URL = "rerun+http://127.0.0.1:9876/proxy"
"""Where Rerun's SDKs connect by default (``rr.GrpcSink()``, ``rr.connect_grpc()``)."""

_SCHEMES = ("rerun", "rerun+http", "rerun+https")
_START_TIMEOUT_S = 20.0

LiveMode = Literal["spawn", "connect", "serve_web"]


@dataclass(frozen=True)
class LiveView:
    """How to watch a run: ``mode``, the ``url`` of ``connect``, and for ``spawn`` and
    ``serve_web`` the address the started viewer binds, its gRPC and web ports."""

    mode: LiveMode
    url: str = DEFAULT_URL
    bind: str = "127.0.0.1"
    grpc_port: int = 9876
    web_port: int = 9090

    @property
    def grpc_url(self) -> str:
        """The gRPC URL the run streams to."""
        if self.mode == "connect":
            return self.url
        return f"rerun+http://{self._host}:{self.grpc_port}/proxy"

    @property
    def web_url(self) -> str:
        """The page to open for ``serve_web``: the web viewer, connected to the server."""
        return f"http://{self._host}:{self.web_port}/?url={quote(self.grpc_url, safe='')}"

    @property
    def _host(self) -> str:
        """``bind`` as a host in a URL (this machine's loopback for "all interfaces")."""
        host = "127.0.0.1" if self.bind in ("0.0.0.0", "::") else self.bind
        return f"[{host}]" if ":" in host else host


def host_port(url: str) -> tuple[str, int]:
    """The host and port of a Rerun gRPC URL; ConfigError naming what is allowed."""
    parts = urlsplit(url)
    if parts.scheme not in _SCHEMES or parts.path != "/proxy" or not parts.hostname:
        raise ConfigError(
            f"--connect {url}: expected rerun://HOST:PORT/proxy, "
            f"rerun+http://… or rerun+https://… (default {DEFAULT_URL})"
        )
    try:
        port = parts.port
    except ValueError:
        raise ConfigError(f"--connect {url}: the port is not a number in 1..65535") from None
    default = 443 if parts.scheme == "rerun+https" else 80
    return parts.hostname, default if port is None else port


def connect_url(value: str) -> str:
    """``--connect``'s value as a URL: a URL as given, a bare port as Rerun's own
    ``rerun+http://127.0.0.1:PORT/proxy`` (``rerun --connect`` reads it the same way)."""
    url = f"rerun+http://127.0.0.1:{value}/proxy" if value.isdigit() else value
    host_port(url)
    return url


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=1.0):
            return True
    except OSError:
        return False


def _rerun_command(*args: str) -> list[str]:
    """The ``rerun`` executable of the installed ``rerun-sdk`` (its ``rerun_cli``)."""
    return [sys.executable, "-m", "rerun_cli", *args]


class LiveSession:
    """The viewer side of a live run: ``open`` before the run (a ``ConfigError`` if there
    is nothing to stream to), ``url`` for the recording's ``GrpcSink``, ``finish`` after it
    (``serve_web`` serves until Ctrl-C there, then stops the server it started)."""

    def __init__(self, view: LiveView) -> None:
        self.view = view
        self._server: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return self.view.grpc_url

    def open(self) -> None:
        view = self.view
        host, port = host_port(view.grpc_url)
        if view.mode == "connect":
            if not _listening(host, port):
                raise ConfigError(
                    f"--connect {view.url}: nothing listens there (start a viewer "
                    "with `rerun`, or `rerun --serve-grpc`, first)"
                )
            return
        if view.mode == "spawn":
            if _listening(host, port):  # a viewer is already there: use it, as rr.spawn does
                return
            command = _rerun_command(
                "--bind", view.bind, "--port", str(view.grpc_port), "--expect-data-soon"
            )
        else:
            if _listening(host, port):
                raise ConfigError(
                    f"--grpc-port {view.grpc_port}: the port is in use on "
                    f"{view.bind}; pass another one"
                )
            command = _rerun_command(
                "--serve-web",
                "--bind",
                view.bind,
                "--port",
                str(view.grpc_port),
                "--web-viewer-port",
                str(view.web_port),
            )
        env = {**os.environ, "RERUN_APP_ONLY": "true"}
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            env=env,
        )
        deadline = time.monotonic() + _START_TIMEOUT_S
        while not _listening(host, port):
            if process.poll() is not None or time.monotonic() > deadline:
                _stop(process)
                what = "viewer" if view.mode == "spawn" else "web viewer server"
                hint = " (no display? use --serve-web)" if view.mode == "spawn" else ""
                raise ConfigError(
                    f"--{view.mode.replace('_', '-')}: the Rerun {what} did not "
                    f"start on {view.bind}:{view.grpc_port}{hint}"
                )
            time.sleep(0.1)
        if view.mode == "serve_web":
            self._server = process
            print(f"formation-ctrl: web viewer at {view.web_url}", file=sys.stderr, flush=True)

    def finish(self, *, wait: bool = True) -> None:
        """After the run: for ``serve_web``, keep serving until Ctrl-C (``wait``), then stop
        the server this session started. Nothing to do for ``spawn`` and ``connect``."""
        if self._server is None:
            return
        try:
            if wait:
                print(
                    f"formation-ctrl: the run is done; still serving it at {self.view.web_url}"
                    " - Ctrl-C to stop",
                    file=sys.stderr,
                    flush=True,
                )
                # a stop signal here ends the serving the user waits for, not the command:
                # it is noted here, not by the command's handler (the run's status stands)
                with noted(interrupt=True):
                    self._server.wait()
        except KeyboardInterrupt:
            pass
        finally:
            _stop(self._server)
            self._server = None


def _stop(process: subprocess.Popen) -> None:
    """Stop ``process`` and its children (the session it leads), by its id."""
    try:
        os.killpg(process.pid, signal.SIGTERM)  # the group outlives a leader that exited
    except ProcessLookupError:
        pass
    try:
        process.wait(timeout=10.0)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
