"""What recordings cost: wall time per scene with and without `--record`, and bytes per scene.

The same `graspbench run` (the isolated protocol on the first `--objects` objects of `realworld`
and `--scenes` clutter piles, `antipodal`, one worker so the scenes run one after another) twice
from empty run folders, once with `--no-record` (the raw baseline) and once recording; the ratio
of the wall times is the recording overhead (the trials themselves are identical: the golden
records do not depend on recording). Bytes per scene are the .rrd sizes; the robot's meshes are
logged once per recording, not per step. Writes benchmarks/results/recording_cost.json.

Run:  python -m benchmarks.recording_cost [--objects 5] [--scenes 1]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.machine import machine_info

RESULTS = Path(__file__).parent / "results" / "recording_cost.json"


def timed_run(out: Path, objects: int, scenes: int, record: bool) -> float:
    command = [sys.executable, "-m", "harness.cli", "run", "--policies", "antipodal",
               "--objects", str(objects), "--scenes", str(scenes), "--workers", "1", "--out", str(out),
               "--record" if record else "--no-record"]  # fmt: skip
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--objects", type=int, default=5, help="at least 5: a pile holds 5")
    parser.add_argument("--scenes", type=int, default=1)
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        plain = timed_run(Path(tmp) / "plain", args.objects, args.scenes, record=False)
        recorded = timed_run(Path(tmp) / "recorded", args.objects, args.scenes, record=True)
        files = sorted((Path(tmp) / "recorded" / "recordings").rglob("*.rrd"))
        sizes = {f.stem: f.stat().st_size for f in files}
    scenes = len(sizes)
    isolated = [v for k, v in sizes.items() if k.startswith("isolated")]
    clutter = [v for k, v in sizes.items() if k.startswith("cluttered")]
    result = {
        "command": f"python -m benchmarks.recording_cost --objects {args.objects} --scenes {args.scenes}",
        "machine": machine_info(),
        "conditions": args.conditions or "not stated",
        "scenes": scenes,
        "wall_s": {"no_record": round(plain, 1), "record": round(recorded, 1)},
        "overhead_ratio": round(recorded / plain, 3),
        "overhead_s_per_scene": round((recorded - plain) / max(scenes, 1), 2),
        "bytes_per_scene": {
            "isolated_median": int(statistics.median(isolated)) if isolated else None,
            "cluttered_median": int(statistics.median(clutter)) if clutter else None,
            "all": sizes,
        },
    }
    RESULTS.write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "machine"}, indent=1))


if __name__ == "__main__":
    main()
