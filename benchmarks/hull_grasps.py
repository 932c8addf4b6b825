"""Scripted grasps before and after the faithful hulls and the grip-force setting, per object and family.

The same scripted top-down grasp (`benchmarks.scripted_grasps.scripted_grasp`, computed from the
object's true surface, so it does not change with the hulls) on the same placement (one seed per
object and pose) is executed on the UR10e + 2F-85 under four conditions:

- hulls `old` (one CoACD run at threshold 0.05, `benchmarks.hull_cost.OLD`) or `new`
  (`PipelineConfig()`: the inflation-bounded search);
- grip force `menagerie` (the model as Menagerie ships it: 38.5 N per pad) or the harness's
  default (100 N, `harness.sim.grip_force`).

"before" is (old, menagerie), "after" is (new, default); the two other cells separate the two
changes. Objects: the procedural `realworld` set and the 20 real meshes in ../shared/objects
(imported as `paper-real` is, with its masses). Writes benchmarks/results/hull_grasps.json and
its tables (.md): per condition the causes and success; per family the share of `slipped` and
the slip mechanisms; per object the inflation under both hull settings and the cause in each
condition. Rows are journalled (benchmarks/results/hull_grasps.partial.jsonl), so a killed run
continues where it stopped.

Run:  python -m benchmarks.hull_grasps [--shared PATH] [--sets realworld paper-real]
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from benchmarks.asset_build import DEFAULT_SHARED, Journal, shared_entries
from benchmarks.hull_cost import OLD
from benchmarks.machine import machine_info
from benchmarks.scripted_grasps import POSES_PER_OBJECT, scripted_grasp
from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import SetEntry, build_entries, set_entries
from harness.execution.factory import make_executor
from harness.execution.ik import ArmIK
from harness.scene.build import build_mjspec, robot_handles, set_scene_state
from harness.scene.isolated import isolated_scene
from harness.scene.spec import DEFAULT_CELL
from harness.scene.table import arm_config
from harness.sim.grip_force import (
    DEFAULT_GRIP_FORCE_N,
    MENAGERIE_FORCE_CAP,
    PAD_FORCE_PER_TENDON_UNIT,
    set_grip_force,
)
from harness.sim.robot import ArmHandles
from harness.versions import outcome_versions

RESULTS = Path(__file__).parent / "results"
MENAGERIE_GRIP_N = MENAGERIE_FORCE_CAP * PAD_FORCE_PER_TENDON_UNIT
"""The squeeze of the unmodified Menagerie servo (its force cap times the linkage ratio)."""
HULLS: dict[str, PipelineConfig] = {"old": OLD, "new": PipelineConfig()}
GRIPS: dict[str, float] = {"menagerie": MENAGERIE_GRIP_N, "default": DEFAULT_GRIP_FORCE_N}
CONDITIONS = [(h, g) for h in HULLS for g in GRIPS]
BEFORE, AFTER = ("old", "menagerie"), ("new", "default")


def family(object_set: str, name: str, source: str) -> str:
    """Procedural objects by generator (`box_003` -> box); real meshes by origin (dexnet, ycb)."""
    if object_set == "paper-real":
        return "ycb" if "/ycb/" in source else "dexnet"
    return name.rsplit("_", 1)[0]


def entries(object_set: str, cache: AssetCache, shared: Path) -> list[SetEntry]:
    return shared_entries(shared) if object_set == "paper-real" else set_entries(object_set, cache)


def attempt(asset: ObjectAsset, pose_index: int, grip_n: float, seed: int, ik: ArmIK) -> dict[str, Any]:
    """The scripted grasp on `asset` in stable pose `pose_index`, placed by `seed`, at `grip_n`."""
    scene = isolated_scene(asset, pose_index, np.random.default_rng(seed))
    spec = build_mjspec(scene, {asset.name: asset})
    handles = robot_handles(scene)
    assert isinstance(handles, ArmHandles)
    set_grip_force(spec, grip_n, handles.gripper.actuator)
    model = spec.compile()
    data = mujoco.MjData(model)
    set_scene_state(model, data, scene)
    placed = scene.objects[0]
    points = asset.surface_points @ placed.transform()[:3, :3].T + placed.transform()[:3, 3]
    grasp = scripted_grasp(points)
    if grasp is None:
        return {"cause": "no_grasp"}
    outcome = make_executor(model, data, scene, ik=ik).execute(grasp, placed.instance)
    return {
        "cause": outcome.cause.value,
        "slip_m": round(outcome.slip_m, 5),
        "slip": outcome.slip,
        "detail": outcome.detail,
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per condition: causes and success rate; per family: slipped share and mechanisms."""
    out: dict[str, Any] = {}
    for hulls, grip in CONDITIONS:
        mine = [r for r in rows if r["hulls"] == hulls and r["grip"] == grip]
        causes = collections.Counter(r["cause"] for r in mine)
        by_family: dict[str, Any] = {}
        for fam in sorted({r["family"] for r in mine}):
            f_rows = [r for r in mine if r["family"] == fam]
            slipped = [r for r in f_rows if r["cause"] == "slipped"]
            mechanisms = collections.Counter(
                (r["slip"] or {}).get("mechanism", "unrecorded") for r in slipped
            )
            by_family[fam] = {
                "attempts": len(f_rows),
                "success": sum(r["cause"] == "success" for r in f_rows),
                "slipped": len(slipped),
                "slipped_share": round(len(slipped) / len(f_rows), 3),
                "slip_mechanisms": dict(mechanisms.most_common()),
            }
        out[f"{hulls}/{grip}"] = {
            "attempts": len(mine),
            "success_rate": round(causes.get("success", 0) / max(len(mine), 1), 3),
            "causes": dict(causes.most_common()),
            "families": by_family,
        }
    return out


def per_object(rows: list[dict[str, Any]], inflation: dict[str, dict[str, float]]) -> list[dict[str, Any]]:
    """One line per object: inflation old and new, and its causes per condition (pose order)."""
    lines = []
    for key in sorted({r["object"] for r in rows}):
        mine = [r for r in rows if r["object"] == key]
        lines.append({
            "object": key,
            "family": mine[0]["family"],
            "inflation": inflation.get(key, {}),
            **{f"{h}/{g}": [r["cause"] for r in sorted(mine, key=lambda r: r["pose"])
                            if r["hulls"] == h and r["grip"] == g] for h, g in CONDITIONS},
        })  # fmt: skip
    return lines


def markdown(result: dict[str, Any]) -> str:
    """The results as tables: per condition, per family (slipped share before and after), and the
    objects whose outcome changed with the hulls."""
    summary = result["summary"]
    before, after = result["before"], result["after"]
    lines = [
        "# Scripted grasps before and after: faithful hulls and the grip-force setting",
        "",
        f"Command: `{result['command']}`. Machine: {result['machine']['cpu']}, "
        f"{result['machine']['cores']} cores; {result['conditions']}. Grip force per pad: "
        + ", ".join(f"{k} {v:.1f} N" for k, v in result["grip_force_n"].items())
        + f". Before = {before}, after = {after}.",
        "",
        "| hulls / grip | attempts | success rate | causes |",
        "|---|---|---|---|",
    ]
    for key, s in summary.items():
        causes = ", ".join(f"{c} {n}" for c, n in s["causes"].items())
        lines.append(f"| {key} | {s['attempts']} | {s['success_rate']:.3f} | {causes} |")
    lines += ["", f"Share of `slipped` per family, {before} -> {after} (mechanisms after):", "",
              "| family | attempts | slipped before | slipped after | mechanisms after |",
              "|---|---|---|---|---|"]  # fmt: skip
    for family_name, b in summary[before]["families"].items():
        a = summary[after]["families"].get(family_name, b)
        mech = ", ".join(f"{m} {n}" for m, n in a["slip_mechanisms"].items()) or "-"
        shares = f"{b['slipped_share']:.2f} | {a['slipped_share']:.2f}"
        lines.append(f"| {family_name} | {b['attempts']} | {shares} | {mech} |")
    lines += ["", "Objects whose causes changed between the hull settings (poses in order):", "",
              "| object | inflation old -> new | " + " | ".join(f"{h}/{g}" for h, g in CONDITIONS) + " |",
              "|---|---|" + "---|" * len(CONDITIONS)]  # fmt: skip
    for o in result["objects"]:
        cells = [", ".join(o[f"{h}/{g}"]) for h, g in CONDITIONS]
        if o["old/menagerie"] != o["new/menagerie"] or o["old/default"] != o["new/default"]:
            inf = o["inflation"]
            lines.append(
                f"| {o['object']} | {inf.get('old', '?')} -> {inf.get('new', '?')} | "
                + " | ".join(cells)
                + " |"
            )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED)
    parser.add_argument("--sets", nargs="+", default=["realworld", "paper-real"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2, help="processes for the asset builds")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    cache = AssetCache()
    journal = Journal(RESULTS / "hull_grasps.partial.jsonl")
    inflation: dict[str, dict[str, float]] = collections.defaultdict(dict)
    ik = ArmIK(arm_config(DEFAULT_CELL))
    for object_set in args.sets:
        set_entries_ = entries(object_set, cache, args.shared)
        for hulls, config in HULLS.items():
            built = build_entries(set_entries_, config, cache, workers=args.workers)
            for index, result in enumerate(built):
                if result.asset is None:
                    print(f"{object_set}/{set_entries_[index].name} ({hulls} hulls): not built", flush=True)
                    continue
                asset = result.asset
                key = f"{object_set}/{asset.name}"
                inflation[key][hulls] = round(asset.report.hull_inflation, 3)
                for pose_index in range(min(POSES_PER_OBJECT, len(asset.stable_poses))):
                    seed = int(np.random.SeedSequence([args.seed, index, pose_index]).generate_state(1)[0])
                    for grip, grip_n in GRIPS.items():
                        row_key = f"{key}/{pose_index}/{hulls}/{grip}"
                        if row_key in journal.rows:
                            continue
                        row = attempt(asset, pose_index, grip_n, seed, ik)
                        row.update(key=row_key, object=key, pose=pose_index, hulls=hulls, grip=grip,
                                   family=family(object_set, asset.name, asset.report.source))  # fmt: skip
                        journal.add(row)
                        print(f"{row_key}: {row['cause']}", flush=True)
    rows = list(journal.rows.values())
    result = {
        "command": f"python -m benchmarks.hull_grasps --sets {' '.join(args.sets)} --seed {args.seed}",
        "machine": machine_info(),
        "versions": outcome_versions(),
        "conditions": args.conditions or "not stated",
        "grip_force_n": GRIPS,
        "before": "/".join(BEFORE),
        "after": "/".join(AFTER),
        "summary": summarise(rows),
        "objects": per_object(rows, inflation),
    }
    (RESULTS / "hull_grasps.json").write_text(json.dumps(result, indent=1))
    (RESULTS / "hull_grasps.md").write_text(markdown(result))
    print(json.dumps(result["summary"], indent=1))


if __name__ == "__main__":
    main()
