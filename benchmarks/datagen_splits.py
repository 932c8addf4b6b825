"""Measure `graspbench datagen` on the training and evaluation splits: time, size, redraws.

Generates each split into its default folder (`<cache>/datagen/<split>-seed0`) exactly as
`graspbench datagen --split SPLIT --workers N` does, and records per split the wall time, the
scenes made now and those already there (a resumed run times only what it made), per-scene
seconds and bytes, the scene kinds, and the recipes thinned to fit. Results are merged per split
into benchmarks/results/datagen_splits.json with the machine and `--conditions` (what else ran).

Run:  python -m benchmarks.datagen_splits [--splits train seen similar novel] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

from benchmarks.machine import machine_info
from harness.datagen.generate import DatagenConfig
from harness.datagen.plan import DEFAULT_SCENES, SPLITS, SplitPlan
from harness.datagen.split import MANIFEST, default_split_dir, run_split
from harness.perception.observation import ObservationConfig

RESULTS = Path(__file__).parent / "results" / "datagen_splits.json"
BUDGET_S = 60 * 60


def measure_split(split: str, workers: int) -> dict[str, Any]:
    """Generate one split's missing scenes and describe the run."""
    config = DatagenConfig(
        plan=SplitPlan(split=split, scenes=DEFAULT_SCENES[split]),  # type: ignore[arg-type]
        observation=ObservationConfig(mode="fused"),
    )
    out = default_split_dir(split, 0)
    start = time.perf_counter()

    def report(summary: dict[str, Any]) -> None:
        print(f"{split} scene {summary['index']}: {sum(summary['seconds'].values()):.1f} s", flush=True)

    result = run_split(config, out, workers, on_scene=report)
    wall_s = time.perf_counter() - start
    made = result.generated
    seconds = [sum(s["seconds"].values()) for s in made]
    manifest = json.loads((out / MANIFEST).read_text())
    return {
        "command": f"graspbench datagen --split {split} --workers {workers}",
        "scenes": DEFAULT_SCENES[split],
        "generated": len(made),
        "already_there": result.skipped,
        "failed": result.failed,
        "wall_s": round(wall_s, 1),
        "within_budget": wall_s < BUDGET_S if result.skipped == 0 else None,
        "scene_s_median": round(statistics.median(seconds), 1) if seconds else None,
        "scene_s_max": round(max(seconds), 1) if seconds else None,
        "bytes_per_scene_median": statistics.median(s["bytes"] for s in made) if made else None,
        "bytes_per_scene_max": max(s["bytes"] for s in made) if made else None,
        "kinds": {k: sum(s["kind"] == k for s in made) for k in ("isolated", "pile", "packed")},
        "redrawn": manifest.get("redrawn", {}),
    }


def main() -> None:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--splits", nargs="*", default=list(SPLITS), choices=SPLITS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--conditions", default="nothing else running", help="what shared the machine")
    args = parser.parse_args()
    data: dict[str, Any] = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {"splits": {}}
    for split in args.splits:
        entry = measure_split(split, args.workers)
        entry["conditions"] = args.conditions
        entry["machine"] = machine_info()
        previous = data["splits"].get(split)
        # A resume that made only the missing scenes keeps the timing of the run that made the rest.
        if previous and entry["already_there"] and "first_run" not in previous:
            entry["first_run"] = {k: previous[k] for k in previous if k != "first_run"}
        elif previous and "first_run" in previous and entry["already_there"]:
            entry["first_run"] = previous["first_run"]
        data["splits"][split] = entry
        RESULTS.write_text(json.dumps(data, indent=1) + "\n")
        brief = {k: entry[k] for k in ("generated", "already_there", "wall_s")}
        print(json.dumps({split: brief}), flush=True)


if __name__ == "__main__":
    main()
