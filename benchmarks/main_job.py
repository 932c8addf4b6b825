"""Time the main job: `graspbench run` with no arguments, from an empty run folder.

Run:  python -m benchmarks.main_job [--workers 0] [--policies NAME ...] [--conditions TEXT]
Writes benchmarks/results/main_job.json (the wall time, the machine, the run's summary) and copies
the run's plots to docs/images/main_job_*.png for docs/protocols.md.
The asset cache is used as it is (build it first with `graspbench assets list --set realworld`
to time the trials alone; the asset build is measured by benchmarks/asset_build.py).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.breakdown import ran_in_s, stage_seconds
from benchmarks.machine import machine_info
from harness.runner.run import STORE_FILE
from harness.versions import outcome_versions

RESULTS = Path(__file__).parent / "results" / "main_job.json"
DOC_IMAGES = Path(__file__).resolve().parents[1] / "docs" / "images"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    parser.add_argument(
        "--policies",
        nargs="*",
        default=None,
        help="another comparison (results in main_job_<policies>.json, no doc images)",
    )
    parser.add_argument(
        "--workers", type=int, default=0, help="worker processes (0: all cores, the default run)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        start = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "harness.cli",
                "run",
                "--out",
                str(out),
                "--workers",
                str(args.workers),
                *(["--policies", *args.policies] if args.policies else []),
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            sys.exit(f"graspbench run failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
        summary = json.loads((out / "summary.json").read_text())
        table = proc.stdout
        stages = stage_seconds(out / STORE_FILE)
        for plot in ("rates.png", "causes.png"):
            if not args.policies:
                shutil.copy(out / plot, DOC_IMAGES / f"main_job_{plot}")
    result = {
        "command": "graspbench run"
        + (f" --workers {args.workers}" if args.workers else "")
        + (f" --policies {' '.join(args.policies)}" if args.policies else ""),
        "wall_s": round(wall, 1),
        "machine": machine_info(),
        "versions": outcome_versions(),
        "conditions": args.conditions or "not stated",
        "printed": table,
        "summary": summary,
        "time": {
            "trials_phase_s": ran_in_s(table),
            "policy_done_at_s": _policy_done_at(table + proc.stderr),
            "stages_doc": "benchmarks/breakdown.py: worker-seconds per stage, summed over the records",
            "stages": stages,
        },
    }
    path = RESULTS.with_name(f"main_job_{'_'.join(args.policies)}.json") if args.policies else RESULTS
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1))
    print(f"graspbench run took {wall:.0f} s")
    print(table)


def _policy_done_at(printed: str) -> dict[str, float]:
    """Per policy, the run's elapsed seconds at its last progress line ("elapsed H:MM:SS")."""
    done: dict[str, float] = {}
    for policy, clock in re.findall(r"\] (\S+) \S+/\d+: .*elapsed ((?:\d+:)?\d+:\d+)", printed):
        parts = [int(x) for x in clock.split(":")]
        done[policy] = float(sum(v * 60**i for i, v in enumerate(reversed(parts))))
    return done


if __name__ == "__main__":
    main()
