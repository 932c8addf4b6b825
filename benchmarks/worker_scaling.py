"""Trials per second against worker processes: the same small run with 1 worker and with 2.

`graspbench run --quick --policies antipodal --trials T --no-record` (5 `realworld` objects: 15 T
isolated trials and one 5-object pile) from an empty run folder, objects prebuilt, once per worker
count. Trials per second are the records over the run's own "ran in" time (preflight, assets,
worker start and the trials); the ratio is against 1 worker in the same invocation. The records of
every worker count are checked to be the same trials.

Run:  python -m benchmarks.worker_scaling [--workers 1 2] [--trials 2] [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.breakdown import ran_in_s
from benchmarks.machine import write_result
from harness.runner.run import STORE_FILE
from harness.store import TrialStore

RESULTS = Path(__file__).parent / "results" / "worker_scaling.json"
POLICY = "antipodal"


def _outcomes(store: Path) -> list[tuple[str, int, str]]:
    with TrialStore(store) as trials:
        return sorted((r.scene_id, r.attempt, r.outcome.cause.value) for r in trials.records(POLICY))


def _run(workers: int, trials: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        command = [sys.executable, "-m", "harness.cli", "run", "--quick", "--policies", POLICY, "--no-record",
                   "--trials", str(trials), "--workers", str(workers), "--out", str(out)]  # fmt: skip
        start = time.perf_counter()
        proc = subprocess.run(command, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            sys.exit(f"graspbench run failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
        ran_in = ran_in_s(proc.stdout) or wall
        outcomes = _outcomes(out / STORE_FILE)
    return {"workers": workers, "wall_s": round(wall, 1), "ran_in_s": ran_in, "records": len(outcomes),
            "trials_per_s": round(len(outcomes) / ran_in, 3), "outcomes": outcomes}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--trials", type=int, default=2, help="isolated trials per (object, pose)")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    rows = [_run(w, args.trials) for w in args.workers]
    same = all(row["outcomes"] == rows[0]["outcomes"] for row in rows)
    base = rows[0]["trials_per_s"]
    for row in rows:
        row["ratio_to_first"] = round(row["trials_per_s"] / base, 2)
        del row["outcomes"]
    workers = " ".join(map(str, args.workers))
    command = f"python -m benchmarks.worker_scaling --workers {workers} --trials {args.trials}"
    write_result(RESULTS, command, args.conditions, same_trials=same, rows=rows)


if __name__ == "__main__":
    main()
