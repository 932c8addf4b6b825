"""`graspbench view`: a run's recordings in the rerun viewer, natively or served to a browser.

Recordings live in RUN/recordings/POLICY/SCENE.rrd (`:` in a policy spec and `/` in a scene id
become `_`). On a machine without a display, `--web` serves rerun's web viewer on localhost: reach
it from a laptop through an SSH tunnel of both ports (the page and the data stream it loads).
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import tyro

from harness.errors import ConfigError
from harness.runner.run import RECORDINGS_DIR

DEFAULT_WEB_PORT = 9090
DEFAULT_DATA_PORT = 9876


def rerun_binary() -> str:
    """The rerun executable the rerun-sdk wheel ships (what its `rerun` script runs), so a server
    can replace this process rather than run under a wrapper that would outlive a SIGTERM."""
    if "RERUN_CLI_PATH" in os.environ:
        return os.environ["RERUN_CLI_PATH"]
    import rerun_cli  # noqa: PLC0415  (only for the viewer)

    folder = Path(rerun_cli.__file__).parent
    bundled = folder / "Rerun.app" / "Contents" / "MacOS" / "Rerun"
    if sys.platform == "darwin" and bundled.exists():
        return str(bundled)
    return str(folder / ("rerun.exe" if sys.platform.startswith("win") else "rerun"))


def recordings(run_dir: Path, scene: str | None, policy: str | None) -> list[Path]:
    """The run's .rrd files, narrowed to one policy and to scenes matching `scene`; ConfigError
    naming what exists when nothing matches."""
    root = run_dir / RECORDINGS_DIR
    files = sorted(root.rglob("*.rrd"))
    if not files:
        raise ConfigError(f"no recordings in {root}; run `graspbench run --record --out {run_dir}`")
    if policy is not None:
        folder = policy.replace(":", "_")
        policies = sorted({f.parent.name for f in files if f.parent != root})
        if folder not in policies:
            raise ConfigError(
                f"no recordings of policy {policy!r} in {root}; recorded: {', '.join(policies)}"
            )
        files = [f for f in files if f.parent.name == folder]
    if scene is not None:
        wanted = scene.replace("/", "_")
        matching = [f for f in files if wanted in f.name]
        if not matching:
            examples = ", ".join(f.stem for f in files[:4])
            raise ConfigError(f"no recording of scene {scene!r} in {root}; scenes look like: {examples}")
        files = matching
    return files


@dataclass(frozen=True)
class View:
    """Open a run's rerun recordings in the viewer, or serve them to a browser (--web)."""

    run_dir: tyro.conf.Positional[Path]
    """A folder written by `graspbench run` (recordings are on by default)."""
    scene: str | None = None
    """One scene: its id (isolated/0003) or part of its file name (cluttered_0003)."""
    policy: str | None = None
    """Only this policy's recordings (its name as the report shows it)."""
    web: bool = False
    """Serve the web viewer on this machine instead of opening a window (for headless machines)."""
    port: int = DEFAULT_WEB_PORT
    """The web viewer's HTTP port (--web)."""
    data_port: int = DEFAULT_DATA_PORT
    """The port the web viewer loads the recordings from (--web)."""

    def run(self) -> int:
        files = recordings(self.run_dir, self.scene, self.policy)
        for f in files:
            print(f)
        env = {**os.environ, "RERUN_ANALYTICS": os.environ.get("RERUN_ANALYTICS", "0")}
        if self.web:
            print(
                f"serving {len(files)} recordings: open http://localhost:{self.port} in a browser; from "
                f"another machine first run `ssh -L {self.port}:localhost:{self.port} -L "
                f"{self.data_port}:localhost:{self.data_port} THIS_HOST`; Ctrl-C stops it",
                file=sys.stderr,
                flush=True,
            )
            command = ["--serve-web", "--web-viewer-port", str(self.port), "--port", str(self.data_port),
                       "--bind", "127.0.0.1", "--hide-welcome-screen"]  # fmt: skip
            sys.stdout.flush()
            # The server runs until stopped: become it, so Ctrl-C and SIGTERM reach it directly.
            binary = rerun_binary()
            os.execve(binary, [binary, *command, *map(str, files)], env)
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            print(
                f"no display here: `graspbench view {self.run_dir} --web` serves them to a browser, or "
                f"copy the files and open them with `rerun FILE.rrd` ({len(files)} files)",
                file=sys.stderr,
            )
            return 0
        return subprocess.call([sys.executable, "-m", "rerun", *map(str, files)], env=env)
