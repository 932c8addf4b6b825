"""`graspbench view`: narrowing to a policy and a scene, clear errors, and the web viewer served."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
import rerun as rr

from harness.cli import main
from harness.cli.view_cmd import recordings
from harness.errors import ConfigError


def _rrd(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("graspbench")
    rec.save(str(path))
    rec.log("log", rr.TextLog("attempt 0: success"))
    rec.flush()
    rec.disconnect()
    return path


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    for policy in ("antipodal", "mypkg.policy_MyPolicy"):
        for scene in ("isolated_0003", "cluttered_0001"):
            _rrd(tmp_path / "recordings" / policy / f"{scene}.rrd")
    return tmp_path


def test_a_policy_and_a_scene_narrow_the_recordings(run_dir: Path) -> None:
    assert len(recordings(run_dir, None, None)) == 4
    (one,) = recordings(run_dir, "isolated/0003", "mypkg.policy:MyPolicy")
    assert one == run_dir / "recordings" / "mypkg.policy_MyPolicy" / "isolated_0003.rrd"
    with pytest.raises(ConfigError, match=r"recorded: antipodal, mypkg\.policy_MyPolicy"):
        recordings(run_dir, None, "random")
    with pytest.raises(ConfigError, match="scenes look like: cluttered_0001"):
        recordings(run_dir, "isolated/0099", None)
    with pytest.raises(ConfigError, match="graspbench run --record"):
        recordings(run_dir / "empty", None, None)


def test_without_a_display_it_lists_the_files_and_names_the_web_option(
    run_dir: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(run_dir), "--policy", "antipodal", "--scene", "cluttered_0001"]) == 0
    printed = capsys.readouterr()
    assert printed.out.strip().endswith("antipodal/cluttered_0001.rrd") and "--web" in printed.err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_web_serves_the_viewer_on_localhost(run_dir: Path) -> None:
    port, data_port = _free_port(), _free_port()
    command = [sys.executable, "-m", "harness.cli", "view", str(run_dir), "--web", "--port", str(port),
               "--data-port", str(data_port), "--policy", "antipodal"]  # fmt: skip
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env={**os.environ, "RERUN_ANALYTICS": "0"})  # fmt: skip
    try:
        status = None
        deadline = time.monotonic() + 60
        while status is None and time.monotonic() < deadline and server.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as page:
                    status = page.status
            except OSError:
                time.sleep(0.5)
        assert status == 200, "the web viewer did not answer"
    finally:
        server.terminate()  # the command became the server (exec), so this stops the server itself
        try:
            out, err = server.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            raise
    assert f"http://localhost:{port}" in err and f"-L {data_port}:localhost:{data_port}" in err
    assert out.count(".rrd") == 2
