"""Measure the detector's inference on real fused clouds: total time and where it goes.

Clouds come from a datagen split (default: seen); each is sampled to the detector's 20,000 points.
For each thread count: a warm-up pass, then `--repeats` timed passes of network + decode + NMS per
cloud, and one profiled pass whose `record_function` stages (backbone, graspable head, seeds,
view, crop distances, grouping, crop MLPs, operation head) say where the time goes. The analytic
`antipodal` policy plans on the same observations in the same run, as the reference a learned
planner is weighed against. The weights do not change the cost (only the seeds' positions), so
an untrained detector with a fixed seed is timed unless `--weights` is given.

It also records what the cylinder prefixes cost in points: per scale, the share of 1,024 seeds
(FPS over the cloud, approaching along the inward normal) with at least `crop_samples` points in
their cylinder, searching the configured prefixes and searching the whole cloud.

Run:  python -m benchmarks.detector_inference [--split seen] [--clouds 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.profiler import ProfilerActivity, profile

from benchmarks.machine import machine_info
from harness.ap.evaluate import stored_observation
from harness.datagen.split import default_split_dir, stored_scenes
from policies.learned.checkpoint import load_detector
from policies.learned.config import DetectorConfig
from policies.learned.decode import decode, ranked_grasps
from policies.learned.detector import GraspDetector
from policies.learned.grouping import (
    ball_neighbours,
    crop_prefixes,
    cylinder_ball_sq,
    cylinder_members,
    farthest_point_sample,
)
from policies.learned.rotation import approach_angle_to_matrix
from policies.registry import get_policy

RESULTS = Path(__file__).parent / "results" / "detector_inference.json"
BUDGET_S = 0.5


def _clouds(split: str, count: int, n_points: int) -> list[tuple[torch.Tensor, torch.Tensor, dict]]:
    out = []
    for path in stored_scenes(default_split_dir(split, 0))[:count]:
        with np.load(path) as npz:
            stored = {k: npz[k] for k in ("cloud_m", "normals", "scene_json")}
        rows = np.random.default_rng(0).choice(len(stored["cloud_m"]), n_points)
        points = torch.from_numpy(stored["cloud_m"][rows].astype(np.float32))[None]
        normals = torch.from_numpy(stored["normals"][rows].astype(np.float32))[None]
        out.append((points, normals, stored_observation(stored, 0.0)))
    return out


def measure(model: GraspDetector, clouds: list, repeats: int) -> dict[str, Any]:
    def once(points: torch.Tensor, normals: torch.Tensor) -> None:
        with torch.inference_mode():
            ranked_grasps(decode(model(points, normals), model.config)[0], model.config, 50)

    once(*clouds[0][:2])
    times = []
    for points, normals, _ in clouds:
        for _ in range(repeats):
            start = time.perf_counter()
            once(points, normals)
            times.append(time.perf_counter() - start)
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        once(*clouds[0][:2])
    stages = {e.key.removeprefix("detector."): round(e.cpu_time_total / 1e3, 1)
              for e in prof.key_averages() if e.key.startswith("detector.")}  # fmt: skip
    return {"median_s": round(statistics.median(times), 3), "max_s": round(max(times), 3),
            "within_budget": statistics.median(times) < BUDGET_S, "stages_ms": stages}  # fmt: skip


def crop_fill(config: DetectorConfig, clouds: list) -> dict[str, list[float]]:
    """Per scale, the mean share of seeds with at least `crop_samples` points in their cylinder."""
    cfg = config
    scales = list(zip(cfg.crop_radii_m, cfg.depths_m, strict=True))
    balls = [cylinder_ball_sq(r, cfg.crop_hmin_m, d) for r, d in scales]
    prefixes = crop_prefixes(cfg.n_points, cfg.crop_radii_m, cfg.crop_prefix_factor)
    out: dict[str, list[float]] = {}
    for name, searched in (("prefixes", prefixes), ("whole_cloud", [cfg.n_points] * len(scales))):
        shares = []
        for points, normals, _ in clouds:
            everywhere = torch.ones(points.shape[:2], dtype=torch.bool)
            index = farthest_point_sample(points, everywhere, cfg.n_seeds)[..., None].expand(-1, -1, 3)
            seeds, inward = torch.gather(points, 1, index), -torch.gather(normals, 1, index)
            rotation = approach_angle_to_matrix(inward, torch.zeros(inward.shape[:2]))
            pairs = ball_neighbours(seeds, points, balls, searched)
            row = []
            for (radius, depth), scale_pairs in zip(scales, pairs, strict=True):
                members, _ = cylinder_members(
                    points, seeds, rotation, scale_pairs, radius, cfg.crop_hmin_m, depth
                )
                count = torch.bincount(members, minlength=cfg.n_seeds)
                row.append(float((count >= cfg.crop_samples).float().mean()))
            shares.append(row)
        out[name] = [round(float(v), 3) for v in np.mean(shares, axis=0)]
    return out


def main() -> None:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--split", default="seen")
    parser.add_argument("--clouds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--weights", type=Path, default=None)
    parser.add_argument("--conditions", default="nothing else running")
    args = parser.parse_args()
    torch.manual_seed(0)
    model = load_detector(args.weights) if args.weights else GraspDetector().eval()
    clouds = _clouds(args.split, args.clouds, model.config.n_points)
    result: dict[str, Any] = {
        "machine": machine_info(("torch", "numpy")),
        "conditions": args.conditions,
        "command": "python -m benchmarks.detector_inference",
        "threads": {},
    }
    for threads in (1, 2):
        torch.set_num_threads(threads)
        result["threads"][str(threads)] = measure(model, clouds, args.repeats)
        print(json.dumps({threads: result["threads"][str(threads)]}), flush=True)
    result["crop_fill_share"] = crop_fill(model.config, clouds)
    antipodal = get_policy("antipodal")
    plan = []
    for _, _, observation in clouds:
        start = time.perf_counter()
        antipodal.plan(observation, np.random.default_rng(0))
        plan.append(time.perf_counter() - start)
    result["antipodal_plan_median_s"] = round(statistics.median(plan), 3)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
