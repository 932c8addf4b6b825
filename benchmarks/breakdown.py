"""Where a run's time goes, from its store: each stage's seconds summed over every trial record.

The workers record each attempt's stages (`TrialRecord.wall_times_s`): the scene's setup with
attempt 0 (`reset/scene` draws it, `reset/compile` builds the MuJoCo model, `reset/observe` the
first observation), then per attempt `policy` (planning), `execute` (the physics of the attempt:
IK plan, approach, close, lift and hold), `next_scene` (removal and resettling in a pile) and
`observe` (the next attempt's observation: `observe/render` the depth and segmentation renders,
`observe/cloud` the noise, fusion and cloud). These are worker-seconds: with 2 workers they add up
to about twice the wall time the workers were busy.
"""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path
from typing import Any

from harness.store import TrialStore

# Stage -> the keys of wall_times_s it sums (the observation split into rendering and the rest).
STAGES: dict[str, tuple[str, ...]] = {
    "scene setup (draw, compile)": ("reset/scene", "reset/compile"),
    "render": ("reset/observe/render", "observe/render"),
    "noise, fusion, cloud": ("reset/observe/cloud", "observe/cloud"),
    "plan (policy)": ("policy",),
    "physics (execute)": ("execute",),
    "pile upkeep (removal, resettle)": ("next_scene",),
}


def stage_seconds(store_path: Path) -> dict[str, dict[str, Any]]:
    """Per policy: seconds per stage, the records' `total` and setup, and each stage's share of
    the worker-seconds accounted for."""
    out: dict[str, dict[str, Any]] = {}
    with TrialStore(store_path) as store:
        for rid in store.run_ids():
            sums: dict[str, float] = defaultdict(float)
            records = store.records(rid)
            for record in records:
                for stage, keys in STAGES.items():
                    sums[stage] += sum(record.wall_times_s.get(k, 0.0) for k in keys)
            accounted = sum(sums.values())
            out[rid] = {
                "records": len(records),
                "worker_s": round(accounted, 1),
                "stages_s": {k: round(v, 1) for k, v in sums.items()},
                "shares_pct": {
                    k: round(100 * v / accounted, 1) if accounted else 0.0 for k, v in sums.items()
                },
            }
    return out


def ran_in_s(printed: str) -> float | None:
    """`graspbench run`'s own "ran in N s" from its output (preflight, assets, workers and trials;
    not the report), None if absent."""
    found = re.search(r"ran in (\d+) s", printed)
    return float(found.group(1)) if found else None
