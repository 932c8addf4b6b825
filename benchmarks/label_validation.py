"""Do the analytic labels agree with the physics? Execute labelled grasps and tabulate success per mu.

Scenes of `train` objects, observed by nobody: each object alone in its most probable stable pose,
and piles of `--pile-objects` objects drawn by the benchmark's own scene path, all with the floating
2F-85 (the benchmark's phases and success predicate, no arm reachability). A grasp's label in its
scene is its object label's mu, or 0 when the scene blocks it (scene labels) or the object label is
invalid. Grasps are drawn stratified by label (`--per-bin` for every mu of 0.1 .. 1.0 and for 0,
spread over the scenes) and executed at the label's width (invalid ones at the full stroke, where
the label's jaws started), aimed at their object. Every draw comes from `--seed`.

Results are journalled per grasp (kill and rerun to resume), then written to
benchmarks/results/label_validation.md with Wilson 95 % intervals, isolated and cluttered apart.

Run:  python -m benchmarks.label_validation [--per-bin 190] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from benchmarks.machine import machine_info
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.env.config import EnvConfig
from harness.env.scenes import draw_scene
from harness.errors import GraspbenchError
from harness.execution.factory import make_executor
from harness.labels.object_labels import MU_SCALE, LabelConfig
from harness.labels.scene_truth import scene_truth
from harness.labels.store import labels_key
from harness.report.stats import wilson_interval
from harness.runner.pool import WorkerPool
from harness.scene.build import build_mjspec, set_scene_state
from harness.scene.spec import SceneSpec
from policies.grasp import MAX_GRASP_WIDTH_M, Grasp

RESULTS = Path(__file__).parent / "results"
BINS = tuple(range(0, MU_SCALE + 1))  # label in tenths; 0: invalid or blocked


@dataclass(frozen=True)
class Job:
    """One scene's grasps: (scene JSON, kind, [(key, instance, bin, t, R, width, depth)])."""

    scene: dict[str, Any]
    kind: str
    grasps: tuple[tuple[str, str, int, list, list, float, float], ...]


def _scenes(assets: dict, seed: int, piles: int, pile_objects: int) -> list[tuple[str, SceneSpec]]:
    env = EnvConfig(assets=tuple(assets.values()), robot="floating")
    rng = np.random.default_rng([seed, 7])
    names = sorted(assets)
    out = [("isolated", draw_scene("isolated", [assets[n]], 0, int(rng.integers(2**31)), env)) for n in names]
    for _ in range(piles):
        chosen = sorted(rng.choice(len(names), size=pile_objects, replace=False))
        try:
            pile = draw_scene("pile", [assets[names[j]] for j in chosen], 0, int(rng.integers(2**31)), env)
            out.append(("pile", pile))
        except GraspbenchError as exc:
            print(f"pile skipped: {exc}", flush=True)
    return out


def plan(
    cache: AssetCache, seed: int, per_bin: int, piles: int, pile_objects: int, objects: int | None
) -> list[Job]:
    """Stratified grasps over isolated scenes and piles of `train` objects (module docstring)."""
    results = build_entries(set_entries("train", cache)[:objects], PipelineConfig(), cache)
    assets = {r.asset.name: r.asset for r in results if r.asset is not None}
    rng = np.random.default_rng([seed, 8])
    pools: dict[int, list[tuple[int, int, int, bool]]] = defaultdict(
        list
    )  # bin -> (scene, object, row, valid)
    scenes = _scenes(assets, seed, piles, pile_objects)
    truths = []
    for s, (_, scene) in enumerate(scenes):
        truth = scene_truth(scene, assets, cache, LabelConfig())
        truths.append(truth)
        for k, (g, blocked) in enumerate(zip(truth.labels.grasps, truth.labels.blocked, strict=True)):
            bins = np.where(blocked, 0, np.rint(g.mu * MU_SCALE).astype(int))
            for row in np.nonzero(bins > 0)[0]:
                pools[int(bins[row])].append((s, k, int(row), True))
            for row in np.nonzero(bins == 0)[0][:: max(1, int(blocked.sum()) // 50)]:
                pools[0].append((s, k, int(row), True))
            invalid = np.flatnonzero(truth.labels.objects[k].labels.mu == 0)
            for flat in rng.choice(invalid, size=min(50, len(invalid)), replace=False):
                pools[0].append((s, k, int(flat), False))
    picked: dict[int, list] = defaultdict(list)
    for b in BINS:
        pool = pools.get(b, [])
        take = rng.choice(len(pool), size=min(per_bin, len(pool)), replace=False) if pool else []
        for i in take:
            s, k, row, valid = pool[int(i)]
            picked[s].append((b, k, row, valid))
    jobs = []
    for s, items in sorted(picked.items()):
        kind, scene = scenes[s]
        labels = truths[s].labels
        grasps = []
        for b, k, row, valid in items:
            obj = labels.objects[k]
            if valid:
                g = labels.grasps[k]
                t, r, w, d = g.translation[row], g.rotation[row], float(g.width_m[row]), float(g.depth_m[row])
            else:
                p, v, a, di = np.unravel_index(row, obj.labels.mu.shape)
                rot_o, pos_o = obj.pose[:3, :3], obj.pose[:3, 3]
                t = rot_o @ obj.labels.points_m[p].astype(np.float64) + pos_o
                r = rot_o @ obj.labels.rotations()[v, a]
                w, d = MAX_GRASP_WIDTH_M, float(obj.labels.depths_m[di])
            key = f"{s}:{k}:{row}:{int(valid)}"
            grasps.append((key, obj.instance, b, t.tolist(), r.tolist(), w, d))
        jobs.append(Job(scene.to_json(), kind, tuple(grasps)))
    return jobs


class Runner:
    """Executes a job's grasps in its scene, one fresh state each (pool worker)."""

    def __init__(self, cache_root: str, objects: int | None) -> None:
        cache = AssetCache(Path(cache_root))
        results = build_entries(set_entries("train", cache)[:objects], PipelineConfig(), cache)
        self.assets = {r.asset.name: r.asset for r in results if r.asset is not None}

    def run(self, job: Job) -> list[dict[str, Any]]:
        scene = SceneSpec.from_json(job.scene)
        model = build_mjspec(scene, self.assets, EnvConfig().sim).compile()
        rows = []
        for key, instance, b, t, r, w, d in job.grasps:
            data = mujoco.MjData(model)
            set_scene_state(model, data, scene)
            executor = make_executor(model, data, scene)
            outcome = executor.execute(Grasp(np.array(t), np.array(r), w, d), instance)
            rows.append({"key": key, "kind": job.kind, "bin": b, "success": outcome.success,
                         "cause": outcome.cause.value})  # fmt: skip
        return rows


def build_runner(payload: tuple[str, int | None]) -> Runner:
    return Runner(*payload)


def _machine_line() -> str:
    info = machine_info()
    versions = ", ".join(f"{k} {v}" for k, v in info["versions"].items())
    return f"{info['cpu']}, {info['cores']} cores, Python {info['python']}; {versions}"


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces the table (options left at None are omitted)."""
    parts = []
    for key, value in vars(args).items():
        if value is None:
            continue
        if isinstance(value, Path):
            value = (
                value.resolve().relative_to(Path.cwd())
                if value.resolve().is_relative_to(Path.cwd())
                else value
            )
        parts.append(f"--{key.replace('_', '-')} {value}")
    return "python -m benchmarks.label_validation " + " ".join(parts)


def write_report(rows: list[dict[str, Any]], command: str, out: Path) -> None:
    lines = [
        "# Label validation: physics success of labelled grasps per friction label",
        "",
        f"Command: `{command}`",
        "",
        f"Machine: {_machine_line()}",
        "",
        "Floating 2F-85, the benchmark's grasp phases and success predicate; label 0 = invalid or",
        "blocked by the scene. Success rate with Wilson 95 % intervals.",
        "",
        "| label mu | kind | grasps | successes | rate | 95 % interval |",
        "|---|---|---|---|---|---|",
    ]
    for b in BINS:
        for kind in ("isolated", "pile", "all"):
            mine = [r for r in rows if r["bin"] == b and (kind == "all" or r["kind"] == kind)]
            if not mine:
                continue
            k = sum(r["success"] for r in mine)
            ci = wilson_interval(k, len(mine))
            label = "0 (invalid)" if b == 0 else f"{b / MU_SCALE:.1f}"
            lines.append(f"| {label} | {kind} | {len(mine)} | {k} | {k / len(mine):.2f} | "
                         f"[{ci.low:.2f}, {ci.high:.2f}] |")  # fmt: skip
    causes: dict[str, int] = defaultdict(int)
    for r in rows:
        if not r["success"]:
            causes[f"{'valid' if r['bin'] else 'invalid'}: {r['cause']}"] += 1
    lines += ["", "Failure causes:", ""] + [f"- {c}: {n}" for c, n in sorted(causes.items())]
    out.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--per-bin", type=int, default=190)
    parser.add_argument("--piles", type=int, default=12)
    parser.add_argument("--pile-objects", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--objects", type=int, default=None, help="only the first N train objects (a smoke run)"
    )
    parser.add_argument("--out", type=Path, default=RESULTS / "label_validation.md")
    args = parser.parse_args()
    cache = AssetCache()
    # Rows belong to one label version: a journal per labels key.
    journal = args.out.with_name(f"{args.out.stem}.{labels_key(LabelConfig())}.partial.jsonl")
    lines = journal.read_text().splitlines() if journal.is_file() else []
    done = {row["key"]: row for row in map(json.loads, lines)}
    jobs = plan(cache, args.seed, args.per_bin, args.piles, args.pile_objects, args.objects)
    todo = [Job(j.scene, j.kind, tuple(g for g in j.grasps if g[0] not in done)) for j in jobs]
    todo = [j for j in todo if j.grasps]
    print(f"{sum(len(j.grasps) for j in jobs)} grasps in {len(jobs)} scenes, {len(done)} done", flush=True)
    payload = (str(cache.root), args.objects)
    pool = WorkerPool(args.workers, "benchmarks.label_validation:build_runner", payload)
    with pool, journal.open("a") as fh:
        for finished in pool.run(todo):
            for row in finished.result or []:
                done[row["key"]] = row
                fh.write(json.dumps(row) + "\n")
            fh.flush()
            print(f"{len(done)} grasps executed", flush=True)
    keys = {g[0] for j in jobs for g in j.grasps}
    write_report([r for k, r in done.items() if k in keys], _command(args), args.out)


if __name__ == "__main__":
    main()
