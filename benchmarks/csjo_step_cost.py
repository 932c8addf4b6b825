"""Where one C-SJO optimisation step spends its time: the operations it dispatches and its functions.

`benchmarks.csjo_refine` times whole refinements; this says why a step costs what it does. On
csjo_refine's scene (25 grasps, the shipped networks, a worker's thread variables, 1 thread):

- operations a step: torch's profiler counts the top-level ATen operations of a refinement of
  two steps and of one step; the difference is one step, split into the forward, autograd's
  backward and Adam. The same count with ScoreNet, then ContactNet's maps, replaced by a constant
  says which of them belong to the analytic terms (rotation, contacts, distances, maps, losses).
- functions: cumulative seconds of the refinement's parts in one full refinement under cProfile
  (which slows it: compare the parts with each other, not with csjo_refine's timings).

Run:  python -m benchmarks.csjo_step_cost [--weights shipped|untrained] [--conditions TEXT]
Writes benchmarks/results/csjo_step_cost.json.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import time
from collections import Counter
from pathlib import Path

import torch
from torch.autograd.profiler_util import FunctionEvent

from benchmarks.csjo_refine import make_refiner, refine_scene, refiner_without, time_refinement
from benchmarks.machine import machine_info
from harness.runner.pool import WORKER_MATH_THREADS
from harness.runner.worker import THREAD_VARIABLES, math_threads
from policies.csjo.refine import Refiner

RESULTS = Path(__file__).parent / "results" / "csjo_step_cost.json"
# cProfile entries reported: (label, file name ending, function name).
FUNCTIONS = [
    ("objective forward (_losses)", "csjo/refine.py", "_losses"),
    ("ScoreNet forward", "csjo/scorenet.py", "__call__"),
    ("ContactNet maps", "csjo/contactnet.py", "maps_projected"),
    ("gripper points (numpy)", "csjo/gripper_points.py", "gripper_points"),
    ("contact geometry", "csjo/contact_geometry.py", "contact_geometry"),
    ("rotation from approach and angle", "learned/rotation.py", "approach_angle_to_matrix"),
    ("contact-map losses", "csjo/contact_map.py", "contact_map_loss"),
    ("backward (autograd)", "torch/_tensor.py", "backward"),
    ("Adam step", "torch/optim/adam.py", "step"),
]


def _phase(event: FunctionEvent) -> str:
    """forward, backward or optimiser: where the operation `event` was dispatched from."""
    parent = event.cpu_parent
    while parent is not None:
        if parent.name.startswith("autograd::engine") or parent.name.endswith("Backward"):
            return "backward"
        if parent.name.startswith("Optimizer."):
            return "optimiser"
        parent = parent.cpu_parent
    return "forward"


def _operations(refiner: Refiner) -> Counter[str]:
    """Top-level ATen operations of one refinement, by phase."""
    grasps, points = refine_scene(0)
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as profile:
        time_refinement(refiner, grasps, points)
    counts: Counter[str] = Counter()
    for event in profile.events() or []:
        parent = event.cpu_parent
        if event.name.startswith("aten::") and (parent is None or not parent.name.startswith("aten::")):
            counts[_phase(event)] += 1
    return counts


def operations_per_step(weights: str, without: str | None = None) -> dict[str, int]:
    """ATen operations one step dispatches, by phase: two steps' refinement less one step's."""
    make = (lambda n: make_refiner(weights, n)) if without is None else (
        lambda n: refiner_without(without, weights, n))  # fmt: skip
    one, two = _operations(make(1)), _operations(make(2))
    step = {phase: two[phase] - one[phase] for phase in ("forward", "backward", "optimiser")}
    return {**step, "total": sum(step.values())}


def function_seconds(weights: str) -> dict[str, float]:
    """Cumulative seconds (under cProfile) of the refinement's parts in one full refinement."""
    refiner = make_refiner(weights)
    grasps, points = refine_scene(0)
    time_refinement(refiner, grasps, points)
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    time_refinement(refiner, grasps, points)
    profiler.disable()
    out = {"refinement under cProfile": round(time.perf_counter() - start, 3)}
    stats = pstats.Stats(profiler).stats  # type: ignore[attr-defined]
    for label, file, name in FUNCTIONS:
        seconds = sum(row[3] for (path, _, fn), row in stats.items() if fn == name and path.endswith(file))
        out[label] = round(seconds, 3)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--weights", choices=("shipped", "untrained"), default="shipped")
    parser.add_argument("--conditions", default="nothing else running", help="what shared the machine")
    args = parser.parse_args()
    if any(name not in os.environ for name in THREAD_VARIABLES):
        with math_threads(WORKER_MATH_THREADS):  # as csjo_refine: a worker's thread variables
            os.execv(sys.executable, [sys.executable, "-m", "benchmarks.csjo_step_cost", *sys.argv[1:]])
    torch.set_num_threads(1)
    result = {
        "machine": machine_info(("torch", "numpy")),
        "conditions": args.conditions,
        "weights": args.weights,
        "threads": 1,
        "operations_per_step": {
            "full": operations_per_step(args.weights),
            "scorenet a constant": operations_per_step(args.weights, "scorenet"),
            "contactnet maps a constant": operations_per_step(args.weights, "contactnet"),
        },
        "function_seconds": function_seconds(args.weights),
    }
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result["operations_per_step"], indent=1))
    print(json.dumps(result["function_seconds"], indent=1))


if __name__ == "__main__":
    main()
