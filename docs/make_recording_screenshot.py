"""The recording screenshot of docs/guide/visualise-a-trial.md, taken from rerun's real web viewer.

Records one `graspbench run` (isolated `antipodal` trials on the first `realworld` objects), serves
one of its scenes with `graspbench view RUN --web`, loads the page in headless Chromium (its
SwiftShader software GL: no GPU, no display), waits for the viewer to load and draw, and saves
docs/images/recording_view.png. Needs the `docs` extra (`pip install -e ".[docs]"`: websockets,
for the DevTools socket) and a Chromium (`apt install chromium`).

Run:  python docs/make_recording_screenshot.py [--scene isolated/0000] [--wait-s 90]
"""

from __future__ import annotations

import argparse
import base64
import json
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

OUT = Path(__file__).parent / "images" / "recording_view.png"
WINDOW = (1600, 900)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_http(url: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.5)
    sys.exit(f"nothing answered at {url} within {seconds:.0f} s")


def _screenshot(browser: str, page_url: str, wait_s: float, out: Path) -> None:
    """Load `page_url` in headless Chromium, wait `wait_s`, save a PNG through the DevTools protocol."""
    try:
        from websockets.sync.client import connect  # noqa: PLC0415
    except ImportError:
        sys.exit('this script needs websockets: pip install -e ".[docs]"')
    port = _free_port()
    profile = tempfile.mkdtemp(prefix="graspbench-chromium-")
    chromium = subprocess.Popen(
        [browser, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--remote-debugging-port={port}",
         f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        _wait_http(f"http://127.0.0.1:{port}/json/version", 30)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as listing:
            target = next(t for t in json.load(listing) if t["type"] == "page")
        with connect(target["webSocketDebuggerUrl"], max_size=None, open_timeout=30) as ws:
            ws.send(json.dumps({"id": 1, "method": "Page.navigate", "params": {"url": page_url}}))
            time.sleep(wait_s)
            ws.send(json.dumps({"id": 2, "method": "Page.captureScreenshot", "params": {"format": "png"}}))
            while True:
                reply = json.loads(ws.recv(timeout=120))
                if reply.get("id") == 2:
                    break
        out.write_bytes(base64.b64decode(reply["result"]["data"]))
    finally:
        chromium.terminate()
        chromium.wait(timeout=30)
        shutil.rmtree(profile, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scene", default="isolated/0000")
    parser.add_argument("--objects", type=int, default=2)
    parser.add_argument(
        "--wait-s", type=float, default=90.0, help="how long the viewer gets to load and draw"
    )
    parser.add_argument(
        "--browser", default=shutil.which("chromium") or shutil.which("chromium-browser") or ""
    )
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    if not args.browser:
        sys.exit("no Chromium found: apt install chromium (or pass --browser PATH)")
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        cli = [sys.executable, "-m", "harness.cli"]
        trials = ["run", "--protocol", "isolated", "--policies", "antipodal", "--workers", "1",
                  "--objects", str(args.objects), "--out", str(run)]  # fmt: skip
        subprocess.run([*cli, *trials], check=True)
        web, data = _free_port(), _free_port()
        view = ["view", str(run), "--web", "--port", str(web), "--data-port", str(data),
                "--policy", "antipodal",
                "--scene", args.scene]  # fmt: skip
        server = subprocess.Popen([*cli, *view])
        try:
            _wait_http(f"http://127.0.0.1:{web}/", 60)
            source = urllib.parse.quote(f"rerun+http://127.0.0.1:{data}/proxy", safe="")
            _screenshot(args.browser, f"http://127.0.0.1:{web}/?url={source}", args.wait_s, args.out)
        finally:
            server.terminate()
            server.wait(timeout=30)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
