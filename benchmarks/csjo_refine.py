"""Measure C-SJO refinement: 300 Adam steps of every grasp of a scene, and where the time goes.

The scene is the target's: 25 grasps (5 objects x 5), each on 256 surface points of its object,
five boxes of 6 x 4 x 4 cm in a row. The shipped ContactNet and ScoreNet are timed by default (the
cost a run pays: ScoreNet's max-pool backward visits only the points that win a channel, so the
weights change the work a little); `--weights untrained` times freshly seeded ones (a checkout with
no shipped weights, or a new size). For each thread count: a warm-up, then `--repeats` timed
refinements, and one profiled refinement whose top functions say where the time goes. The shares
of the two networks are measured by subtraction: the same refinement with ScoreNet, then
ContactNet's per-step maps, replaced by a constant of the same shape (what remains is the gripper
points, the contact maps and their losses, Adam and autograd's bookkeeping).

Run:  python -m benchmarks.csjo_refine [--repeats 5] [--threads 1 2] [--weights shipped|untrained]
          [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.machine import machine_info
from harness.runner.pool import WORKER_MATH_THREADS
from harness.runner.worker import THREAD_VARIABLES, math_threads
from policies.csjo.contactnet import ContactNet
from policies.csjo.grasp_tensors import GraspTensors
from policies.csjo.refine import CsjoConfig, Refiner
from policies.csjo.scorenet import ScoreNet
from policies.csjo.weights import load_net

RESULTS = Path(__file__).parent / "results" / "csjo_refine.json"
GRASPS, POINTS = 25, 256


def refine_scene(seed: int) -> tuple[GraspTensors, torch.Tensor]:
    """25 top-down grasps on five 6 x 4 x 4 cm boxes' surface points."""
    rng = np.random.default_rng(seed)
    half = np.array([0.03, 0.02, 0.02])
    local = rng.uniform(-1, 1, (GRASPS, POINTS, 3)) * half
    axis = rng.integers(0, 3, (GRASPS, POINTS))
    np.put_along_axis(
        local, axis[..., None], (np.sign(rng.uniform(-1, 1, (GRASPS, POINTS))) * half[axis])[..., None], -1
    )
    offsets = np.repeat(np.arange(5) * 0.1, 5)[:, None] * np.array([1.0, 0.0, 0.0])
    points = torch.from_numpy((local + offsets[:, None]).astype(np.float32))
    t = offsets + np.column_stack([rng.uniform(-0.02, 0.02, GRASPS), np.zeros(GRASPS), np.full(GRASPS, 0.02)])
    grasps = GraspTensors(
        translation=torch.from_numpy(t.astype(np.float32)),
        approach=torch.tensor([[0.0, 0.0, -1.0]]).repeat(GRASPS, 1),
        angle=torch.from_numpy(rng.uniform(0, np.pi, GRASPS).astype(np.float32)),
        width=torch.full((GRASPS,), 0.05),
        depth=torch.full((GRASPS,), 0.02),
        score=torch.full((GRASPS,), 0.5),
    )
    return grasps, points


def time_refinement(refiner: Refiner, grasps: GraspTensors, points: torch.Tensor) -> float:
    valid = torch.ones(points.shape[:2], dtype=torch.bool)
    streams = [np.random.default_rng([0, g]) for g in range(GRASPS)]
    start = time.perf_counter()
    refiner.refine(grasps, points, valid, streams)
    return time.perf_counter() - start


def make_refiner(weights: str, iterations: int = CsjoConfig.iterations) -> Refiner:
    """A refiner of every grasp (none skipped) with the shipped or freshly seeded networks."""
    if weights == "shipped":
        contactnet, scorenet = load_net("contactnet"), load_net("scorenet")
    else:
        torch.manual_seed(0)
        contactnet, scorenet = ContactNet(), ScoreNet()
    config = CsjoConfig(skip_score_above=None, iterations=iterations)
    return Refiner(contactnet, scorenet, config)  # type: ignore[arg-type]


def refiner_without(part: str, weights: str, iterations: int = CsjoConfig.iterations) -> Refiner:
    """A refiner whose ScoreNet (`part` "scorenet") or ContactNet maps ("contactnet") cost nothing."""
    refiner = make_refiner(weights, iterations)
    if part == "scorenet":
        refiner.score = lambda points, valid, t, rotation, width, depth, gripper: 0.0 * width  # type: ignore[method-assign, assignment]
    else:
        zeros = torch.zeros(GRASPS, POINTS)
        refiner.contactnet.maps_projected = lambda projected, centre, gripper: (zeros, zeros)  # type: ignore[method-assign]
    return refiner


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--weights", choices=("shipped", "untrained"), default="shipped")
    parser.add_argument("--conditions", default="nothing else running", help="what shared the machine")
    args = parser.parse_args()
    if any(name not in os.environ for name in THREAD_VARIABLES):
        # numpy's OpenBLAS reads its thread count when it loads, and its idle threads spin on the
        # second core: measure with the variables a run's workers start with
        with math_threads(WORKER_MATH_THREADS):
            os.execv(sys.executable, [sys.executable, "-m", "benchmarks.csjo_refine", *sys.argv[1:]])
    refiner = make_refiner(args.weights)
    grasps, points = refine_scene(0)
    rows = {}
    for threads in args.threads:
        torch.set_num_threads(threads)
        time_refinement(refiner, grasps, points)
        times = [time_refinement(refiner, grasps, points) for _ in range(args.repeats)]
        profiler = cProfile.Profile()
        profiler.enable()
        time_refinement(refiner, grasps, points)
        profiler.disable()
        text = io.StringIO()
        pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(8)
        median = statistics.median(times)
        without = {}
        for part in ("scorenet", "contactnet"):
            stubbed = refiner_without(part, args.weights)
            time_refinement(stubbed, grasps, points)
            again = [time_refinement(stubbed, grasps, points) for _ in range(args.repeats)]
            without[part] = statistics.median(again)
        rows[str(threads)] = {
            "median_s": round(median, 3),
            "min_s": round(min(times), 3),
            "all_s": [round(t, 3) for t in times],
            "within_2s": median < 2.0,
            "scorenet_s": round(median - without["scorenet"], 3),
            "contactnet_maps_s": round(median - without["contactnet"], 3),
            "rest_s": round(without["scorenet"] + without["contactnet"] - median, 3),
            "profile": text.getvalue().splitlines()[-14:],
        }
        print(threads, "threads:", rows[str(threads)]["median_s"], "s", flush=True)
    thread_env = {name: os.environ[name] for name in THREAD_VARIABLES}
    nets = {"contactnet": refiner.contactnet.config.to_json(), "scorenet": refiner.scorenet.config.to_json()}
    result = {"machine": machine_info(("torch", "numpy")), "conditions": args.conditions, "grasps": GRASPS,
              "thread_variables": thread_env, "weights": args.weights, "nets": nets,
              "points": POINTS, "iterations": refiner.config.iterations, "threads": rows}  # fmt: skip
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
