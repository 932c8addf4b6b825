"""How far the procedural `realworld` set is from the paper's real meshes (`paper-real`), per family.

Runs the paper protocol with one policy (default `antipodal`) on both sets with the same seed and
scale (`graspbench run --set S --policies P --trials T --scenes 10T --no-record --out
runs/gap-S-Tx --resume`, so a killed run continues), then compares them per group: `dexnet`
(realworld's 13 `novel` adversarial shapes vs the 13 Dex-Net meshes) and `ycb` (its 7 `similar`
household shapes vs the 7 YCB objects): isolated SR with Wilson intervals and causes, and the
objects' geometry (mass, largest extent, hull count, inflation). Clutter SR and SCR are per set
(piles mix both groups). `paper-real` must be imported first (the README's command; this script
runs it when the set is missing). Writes benchmarks/results/set_gap.json and .md.

Run:  python -m benchmarks.set_gap [--policy antipodal] [--times 1] [--shared PATH]
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

from benchmarks.asset_build import DEFAULT_SHARED, PAPER_MASSES
from benchmarks.machine import machine_info
from benchmarks.paper_protocol import PAPER_CLUTTER_SCENES
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import available_sets, build_entries, set_entries
from harness.protocols.protocols import ProtocolScale, protocol_tasks
from harness.report.stats import wilson_interval
from harness.runner.run import STORE_FILE
from harness.store import TrialStore
from harness.versions import outcome_versions

RESULTS = Path(__file__).parent / "results"
SETS = ("realworld", "paper-real")


def group(object_set: str, name: str, source: str) -> str:
    """`dexnet` or `ycb`: the paper's two kinds of object, in either set."""
    if object_set == "paper-real":
        return "ycb" if "/ycb/" in source else "dexnet"
    return "ycb" if name.startswith("similar") else "dexnet"


def ensure_paper_real(cache: AssetCache, shared: Path) -> None:
    if "paper-real" in available_sets(cache):
        return
    command = [sys.executable, "-m", "harness.cli", "assets", "import", str(shared), "--set", "paper-real",
               "--masses", str(PAPER_MASSES)]  # fmt: skip
    if subprocess.run(command, check=False).returncode != 0:
        sys.exit(f"importing paper-real failed: {' '.join(command)}")


def run_set(object_set: str, policy: str, times: int, seed: int, workers: int) -> Path:
    out = Path("runs") / f"gap-{object_set}-{times}x"
    scenes = str(PAPER_CLUTTER_SCENES * times)
    cli = ["run", "--set", object_set, "--policies", policy, "--seed", str(seed), "--trials", str(times),
           "--scenes", scenes, "--workers", str(workers), "--no-record", "--out", str(out),
           "--resume"]  # fmt: skip
    if subprocess.run([sys.executable, "-m", "harness.cli", *cli], check=False).returncode != 0:
        sys.exit(f"graspbench {' '.join(cli)} failed; rerun this script to resume it")
    return out


def objects_table(object_set: str, cache: AssetCache) -> dict[str, dict[str, Any]]:
    """name -> group and geometry of every object of the set (built or loaded from the cache)."""
    table = {}
    for result in build_entries(set_entries(object_set, cache), PipelineConfig(), cache):
        if result.asset is None:
            continue
        a = result.asset
        table[a.name] = {
            "group": group(object_set, a.name, a.report.source),
            "mass_kg": a.physics.mass_kg,
            "extent_m": float(a.extents_m.max()),
            "hulls": a.report.hull_count,
            "inflation": a.report.hull_inflation,
        }
    return table


def compare_set(
    object_set: str, out: Path, policy: str, objects: dict[str, dict[str, Any]]
) -> dict[str, Any]:
    """Isolated results per group and the clutter summary of one set's run."""
    with TrialStore(out / STORE_FILE) as store:
        info = store.run_info(policy)
        records = store.records(policy)
    identity = info.config
    tasks = protocol_tasks("paper", identity["objects"], identity["seed"], ProtocolScale(**identity["scale"]))
    scene_object = {t.scene_id: t.objects[0] for t in tasks if len(t.objects) == 1}
    groups: dict[str, Any] = {}
    for name in ("dexnet", "ycb"):
        mine = [
            r
            for r in records
            if r.scene_id in scene_object and objects[scene_object[r.scene_id]]["group"] == name
        ]
        causes = collections.Counter(r.outcome.cause.value for r in mine)
        k, n = causes.get("success", 0), len(mine)
        interval = wilson_interval(k, n)
        sr = {"k": k, "n": n, "rate": round(k / max(n, 1), 4),
              "interval": [round(interval.low, 4), round(interval.high, 4)]}  # fmt: skip
        members = [o for o in objects.values() if o["group"] == name]
        groups[name] = {
            "objects": len(members),
            "isolated_sr": sr,
            "causes": dict(causes.most_common()),
            "median_mass_kg": round(statistics.median(o["mass_kg"] for o in members), 4),
            "median_extent_m": round(statistics.median(o["extent_m"] for o in members), 4),
            "median_hulls": statistics.median(o["hulls"] for o in members),
            "median_inflation": round(statistics.median(o["inflation"] for o in members), 3),
        }  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())["policies"][policy]["protocols"]
    clutter = summary["cluttered"]
    return {"groups": groups, "cluttered_sr": clutter["sr"], "cluttered_scr": clutter["scr"]}


def markdown(result: dict[str, Any]) -> str:
    lines = [
        "# Procedural `realworld` vs the paper's real meshes (`paper-real`)",
        "",
        f"Command: `{result['command']}`. Policy `{result['policy']}`, seed {result['seed']}, "
        f"{result['times']}x the paper's trials. Machine: {result['machine']['cpu']}, "
        f"{result['machine']['cores']} cores.",
        "",
        "| group | set | objects | isolated SR (%) [95 % CI] | causes | median mass kg | median extent m "
        "| median hulls | median inflation |",
        "|---|---|---|---|---|---|---|---|---|",
    ]  # fmt: skip
    for name in ("dexnet", "ycb"):
        for object_set in SETS:
            g = result["sets"][object_set]["groups"][name]
            sr = g["isolated_sr"]
            causes = ", ".join(f"{c} {v}" for c, v in g["causes"].items())
            lines.append(
                f"| {name} | {object_set} | {g['objects']} | {100 * sr['rate']:.1f} ({sr['k']}/{sr['n']}) "
                f"[{100 * sr['interval'][0]:.1f}, {100 * sr['interval'][1]:.1f}] | {causes} | "
                f"{g['median_mass_kg']} | {g['median_extent_m']} | {g['median_hulls']} | "
                f"{g['median_inflation']} |"
            )
    lines += ["", "| set | cluttered SR | cluttered SCR |", "|---|---|---|"]
    for object_set in SETS:
        s = result["sets"][object_set]
        sr, scr = s["cluttered_sr"], s["cluttered_scr"]
        lines.append(f"| {object_set} | {100 * sr['rate']:.1f} ({sr['k']}/{sr['n']}) | "
                     f"{100 * scr['rate']:.1f} ({scr['k']}/{scr['n']}) |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--policy", default="antipodal")
    parser.add_argument("--times", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED)
    parser.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    cache = AssetCache()
    ensure_paper_real(cache, args.shared)
    result: dict[str, Any] = {
        "command": f"python -m benchmarks.set_gap --policy {args.policy} --times {args.times} "
        f"--seed {args.seed}",
        "policy": args.policy,
        "seed": args.seed,
        "times": args.times,
        "machine": machine_info(),
        "versions": outcome_versions(),
        "conditions": args.conditions or "not stated",
        "sets": {},
    }
    for object_set in SETS:
        out = run_set(object_set, args.policy, args.times, args.seed, args.workers)
        result["sets"][object_set] = compare_set(
            object_set, out, args.policy, objects_table(object_set, cache)
        )
    (RESULTS / "set_gap.json").write_text(json.dumps(result, indent=1))
    (RESULTS / "set_gap.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
