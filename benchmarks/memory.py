"""Memory of a long run: the main process and every worker, sampled as the trials go.

Runs `graspbench run --protocol isolated --policies antipodal --trials T` (60 trials per repeat on
`realworld`; the default 9 gives 540), reads each process's resident set (VmRSS in /proc) every
half second, and the finished-trial count from the run's progress lines. The results file holds
the samples and, per process, the peak and the resident set at a quarter, half and all of the
trials, and the slope of a least-squares line through the second half (MB per 100 trials): a
leak shows as a slope that does not fall to zero once the caches are warm. Linux only (/proc).

Run:  python -m benchmarks.memory [--trials 9] [--workers 2] [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from benchmarks.machine import machine_info

RESULTS = Path(__file__).parent / "results" / "memory.json"
SAMPLE_EVERY_S = 0.5
_PROGRESS = re.compile(r"^\[(\d+)/(\d+)\]")


def rss_mb(pid: int) -> float | None:
    """Resident set of process `pid` in MB, None once it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def workers_of(pid: int) -> list[int]:
    """The multiprocessing workers `pid` spawned (its children running `spawn_main`)."""
    found = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            text = status.read_text()
            cmdline = (status.parent / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = next((line.split()[1] for line in text.splitlines() if line.startswith("PPid:")), "")
        if ppid == str(pid) and b"spawn_main" in cmdline:
            found.append(int(status.parent.name))
    return sorted(found)


def summarise(samples: list[dict], key: str) -> dict[str, float | None]:
    """Peak, the resident set at 25/50/100 % of the trials, and the second half's slope."""
    points = [(s["trials"], s[key]) for s in samples if s.get(key) is not None and s["trials"] > 0]
    if len(points) < 4:
        return {"peak_mb": None}
    trials, mb = np.array(points, dtype=float).T
    total = trials.max()

    def at(fraction: float) -> float:
        return float(mb[np.searchsorted(trials, fraction * total, side="left").clip(max=len(mb) - 1)])

    half = trials >= total / 2
    slope = np.polyfit(trials[half], mb[half], 1)[0] * 100.0 if half.sum() >= 2 else float("nan")
    return {
        "peak_mb": round(float(mb.max()), 1),
        "at_25pct_mb": round(at(0.25), 1),
        "at_50pct_mb": round(at(0.5), 1),
        "at_end_mb": round(float(mb[-1]), 1),
        "second_half_slope_mb_per_100_trials": round(float(slope), 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--trials", type=int, default=9, help="repeats per (object, pose): 60 trials each")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--conditions", default="not stated", help="what else ran on the machine")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp()) / "run"
    cli = ["run", "--protocol", "isolated", "--policies", "antipodal", "--trials", str(args.trials),
           "--workers", str(args.workers), "--no-record", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "harness.cli", *cli],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    done = [0]
    tail: collections.deque[str] = collections.deque(maxlen=20)  # what a failure printed last

    def read_progress() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            tail.append(line)
            if match := _PROGRESS.match(line):
                done[0] = int(match.group(1))

    reader = threading.Thread(target=read_progress, daemon=True)
    reader.start()
    start = time.perf_counter()
    samples: list[dict] = []
    slots: dict[int, str] = {}
    while proc.poll() is None:
        sample: dict = {
            "t_s": round(time.perf_counter() - start, 1),
            "trials": done[0],
            "main": rss_mb(proc.pid),
        }
        for pid in workers_of(proc.pid):
            slot = slots.setdefault(pid, f"worker{len(slots)}")
            sample[slot] = rss_mb(pid)
        samples.append(sample)
        time.sleep(SAMPLE_EVERY_S)
    reader.join(timeout=5)
    if proc.returncode != 0:
        sys.exit(
            f"graspbench run failed ({proc.returncode}); it ended with:\n{''.join(tail)}run folder: {out}"
        )
    shutil.rmtree(out.parent, ignore_errors=True)  # the trials are not the point; their memory is
    keys = ["main", *dict.fromkeys(slots.values())]
    result = {
        "command": "graspbench " + " ".join(cli),
        "machine": machine_info(),
        "conditions": args.conditions,
        "wall_s": round(time.perf_counter() - start, 1),
        "trials": done[0],
        "processes": {key: summarise(samples, key) for key in keys},
        "worker_pids_seen": len(slots),
        "samples": samples,
    }
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("wall_s", "trials", "processes", "worker_pids_seen")}, indent=1))


if __name__ == "__main__":
    main()
