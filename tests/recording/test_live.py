"""formation-ctrl run --connect / --serve-web (formation_ctrl.recording.live): the run streams
to a local Rerun gRPC server what it writes to its file; --serve-web listens on loopback
only, serves the web viewer, and stops its server on Ctrl-C; nothing to stream to is bad
input (exit 2, nothing written)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from conftest import ROOT

from formation_ctrl.cli import main
from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import read_recording, summarize
from formation_ctrl.recording.live import DEFAULT_URL, LiveView, connect_url, host_port

SMOKE = str(ROOT / "scenarios" / "smoke.yaml")
FORMATION_CTRL = Path(sys.executable).with_name("formation-ctrl")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_listening(port: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listens on 127.0.0.1:{port}")


def _listeners(port: int) -> set[str]:
    """The local addresses (hex, as in /proc/net/tcp*) of the sockets listening on ``port``."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


def test_urls() -> None:
    assert connect_url("9877") == "rerun+http://127.0.0.1:9877/proxy"
    assert host_port(DEFAULT_URL) == ("127.0.0.1", 9876)
    for bad in ("http://127.0.0.1:9876/proxy", "rerun+http://127.0.0.1:9876/", "localhost"):
        with pytest.raises(ConfigError, match="expected rerun://HOST:PORT/proxy"):
            connect_url(bad)
    view = LiveView("serve_web", grpc_port=9001, web_port=9002)
    assert view.grpc_url == "rerun+http://127.0.0.1:9001/proxy"
    assert (
        view.web_url == "http://127.0.0.1:9002/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9001%2Fproxy"
    )


def test_connect_to_nothing_is_bad_input(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run.rrd"
    code = main(["run", SMOKE, "-o", str(out), "--connect", str(_free_port())])
    assert code == 2 and not out.exists()
    assert "nothing listens there" in capsys.readouterr().err


def _saved_once_complete(saved: Path, copy: Path, timeout: float = 120.0):
    """What the server has saved, read back once it holds the run's final status (the server
    writes what it received on its own schedule: on a loaded machine the last chunks arrive
    after the run has returned). Its copy gets a footer (the server writes none)."""
    deadline = time.monotonic() + timeout
    snapshot = copy.with_name(copy.name + ".saved")
    while True:
        if saved.is_file():
            snapshot.write_bytes(saved.read_bytes())
            rewrite = [
                sys.executable,
                "-m",
                "rerun_cli",
                "rrd",
                "optimize",
                str(snapshot),
                "-o",
                str(copy),
            ]
            try:
                subprocess.run(
                    rewrite,
                    capture_output=True,
                    check=True,
                    env={**os.environ, "RERUN_APP_ONLY": "true"},
                )
                if (data := read_recording(copy)).status == "completed":
                    return data
            except Exception:
                if time.monotonic() > deadline:
                    raise
        if time.monotonic() > deadline:
            raise AssertionError(f"{saved}: the server never saved the completed run")
        time.sleep(0.5)


def test_connect_streams_the_recording(tmp_path: Path) -> None:
    port, received, out = _free_port(), tmp_path / "received.rrd", tmp_path / "run.rrd"
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rerun_cli",
            "--serve-grpc",
            "--bind",
            "127.0.0.1",
            "--port",
            str(port),
            "--save",
            str(received),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env={**os.environ, "RERUN_APP_ONLY": "true"},
    )
    try:
        _wait_listening(port)
        assert (
            main(
                [
                    "run",
                    SMOKE,
                    "-o",
                    str(out),
                    "--horizon",
                    "0.5",
                    "--connect",
                    f"rerun+http://127.0.0.1:{port}/proxy",
                ]
            )
            == 0
        )
        streamed = _saved_once_complete(received, tmp_path / "copy.rrd")
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    written = read_recording(out)
    assert summarize(streamed) == summarize(written)
    assert streamed.status == "completed" and streamed.time.size == written.time.size > 10


def test_serve_web_on_loopback_until_ctrl_c(tmp_path: Path) -> None:
    grpc_port, web_port, out = _free_port(), _free_port(), tmp_path / "run.rrd"
    run = subprocess.Popen(
        [
            str(FORMATION_CTRL),
            "run",
            SMOKE,
            "-o",
            str(out),
            "--horizon",
            "0.3",
            "--serve-web",
            "--grpc-port",
            str(grpc_port),
            "--web-port",
            str(web_port),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines = []
        for line in run.stderr:  # the URL first, then "still serving" once the run is done
            lines.append(line)
            if "still serving" in line:
                break
        assert any(f"http://127.0.0.1:{web_port}/?url=" in line for line in lines), lines
        assert out.is_file()
        for port in (grpc_port, web_port):
            assert _listeners(port) == {"0100007F"}  # 127.0.0.1 only
        with urllib.request.urlopen(f"http://127.0.0.1:{web_port}/", timeout=30) as page:
            assert page.status == 200
        run.send_signal(signal.SIGINT)
        assert run.wait(timeout=60) == 0
    finally:
        if run.poll() is None:
            run.kill()
    for port in (grpc_port, web_port):
        assert _listeners(port) == set()  # the server it started is gone
