"""What faithful hulls cost in simulation: mj_step time of a settled 5-object pile, new hulls vs old.

"Old" is the decomposition before the faithful-hull search (one CoACD run at threshold 0.05 with
CoACD's preprocessing on auto, no hull cap); "new" is `PipelineConfig()`. The same five objects
(the real meshes with the most hulls under the new settings), the same seed and the same pile
recipe; the pile is settled in each model, then `mj_step` is timed over `STEPS` steps with the arm
at home (the raw baseline is the same model with the objects' collisions off). Each is timed twice:
with island sleeping, as the harness runs (a pile at rest stops being simulated, so its hulls cost
little until something touches it), and with sleeping off, every contact computed each step (the
cost while the gripper stirs the pile, and the bound). Ratios are of medians of `REPEATS`
repetitions measured in this one run.

Run:  python -m benchmarks.hull_cost [--shared PATH]   (writes benchmarks/results/hull_cost.json)
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from benchmarks.asset_build import DEFAULT_SHARED, shared_entries
from benchmarks.machine import machine_info
from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries
from harness.scene.build import compile_scene
from harness.scene.clutter import pile_scene

OLD = PipelineConfig(coacd_thresholds=(0.05,), coacd_preprocess="auto", coacd_max_hulls=1_000_000)
STEPS = 2000
REPEATS = 5
PILE_SEED = 0
OBJECTS = 5


def _step_time(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float]:
    """(median seconds per step, mean contacts) over REPEATS runs of STEPS steps from the keyframe."""
    times, contacts = [], []
    for _ in range(REPEATS):
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        start = time.perf_counter()
        for _ in range(STEPS):
            mujoco.mj_step(model, data)
            contacts.append(data.ncon)
        times.append((time.perf_counter() - start) / STEPS)
    return statistics.median(times), float(np.mean(contacts))


def _set_sleep(model: mujoco.MjModel, on: bool) -> None:
    bit = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    model.opt.enableflags = (model.opt.enableflags | bit) if on else (model.opt.enableflags & ~bit)


def measure(assets: list[ObjectAsset]) -> dict:
    scene = pile_scene(assets, np.random.default_rng(PILE_SEED), seed=PILE_SEED)
    by_name = {a.name: a for a in assets}
    model, data = compile_scene(scene, by_name)
    out: dict = {"objects": [a.name for a in assets], "hulls": [len(a.hulls) for a in assets]}
    for label, on in (("sleep", True), ("awake", False)):
        _set_sleep(model, on)
        per_step, contacts = _step_time(model, data)
        out[label] = {"step_ms": round(1000 * per_step, 4), "contacts_mean": round(contacts, 1)}
    instances = {o.instance for o in scene.objects}
    object_geoms = [g for g in range(model.ngeom) if model.geom(g).name.split("/")[0] in instances]
    model.geom_contype[object_geoms] = 0
    model.geom_conaffinity[object_geoms] = 0
    model.body_gravcomp[:] = 1.0  # objects without collisions would fall through the table
    _set_sleep(model, False)
    raw, _ = _step_time(model, data)
    out["step_ms_objects_without_collision"] = round(1000 * raw, 4)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "hull_cost.json")
    args = parser.parse_args()
    cache = AssetCache()
    entries = shared_entries(args.shared)
    new = [r.asset for r in build_entries(entries, PipelineConfig(), cache) if r.asset is not None]
    chosen = sorted(new, key=lambda a: -len(a.hulls))[:OBJECTS]
    names = {a.name for a in chosen}
    old = [r.asset for r in build_entries([e for e in entries if e.name in names], OLD, cache) if r.asset]
    order = {a.name: i for i, a in enumerate(chosen)}
    old.sort(key=lambda a: order[a.name])
    result = {
        "machine": machine_info(),
        "steps": STEPS,
        "repeats": REPEATS,
        "old_config": OLD.key_json(),
        "new": measure(chosen),
        "old": measure(old),
    }
    for label in ("sleep", "awake"):
        ratio = result["new"][label]["step_ms"] / result["old"][label]["step_ms"]
        result[f"new_over_old_step_time_{label}"] = round(ratio, 3)
    args.out.write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "machine"}, indent=1))


if __name__ == "__main__":
    main()
