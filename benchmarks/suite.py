"""The whole speed and scale suite in one command, into one results file.

Each part is one of the benchmark scripts, run as its own process with its own defaults, so each
writes the results file its documented command writes (the long memory check is quoted from its
last run unless `--long`). From each, the suite takes its headline figures, each beside the raw
baseline it was measured against in the same run (the ratio) and its target where the project has
one. What else ran on the machine is sampled before each part (load average and the busiest other
processes), so a noisy figure can be told from a slow one.

Run:  python -m benchmarks [--only PART ...] [--long] [--conditions TEXT]
Writes benchmarks/results/suite.json and suite.md.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from benchmarks.machine import machine_info
from benchmarks.machine_load import machine_load
from harness.headless import configure_gl
from harness.versions import outcome_versions

RESULTS = Path(__file__).parent / "results"


@dataclass(frozen=True)
class Figure:
    """One headline number: `value` against `baseline` measured in the same run (`ratio` = value /
    baseline), and the target it is held to (`met` None where there is none)."""

    part: str
    name: str
    value: float | None
    unit: str
    baseline: str = ""
    baseline_value: float | None = None
    ratio: float | None = None
    target: str = ""
    met: bool | None = None


def _ratio(a: float | None, b: float | None) -> float | None:
    return round(a / b, 3) if a is not None and b else None


def _physics(r: dict[str, Any]) -> list[Figure]:
    out = []
    for mode, row in r["results"].items():
        ratio = row["ratio"]
        name = f"harness attempt / raw mj_step, {mode} objects"
        base = "raw mj_step, same steps and model"
        out.append(Figure("physics_overhead", name, ratio, "x", base, 1.0, ratio, "<= 1.3", ratio <= 1.3))
    return out


def _perception(r: dict[str, Any]) -> list[Figure]:
    f = r["figures"]
    fps, bare = f["depth_fps"], f["depth_fps_bare_renderer"]
    name, base = "depth frames per second at 640x480", "bare mujoco.Renderer"
    return [
        Figure("perception", name, fps, "fps", base, bare, _ratio(fps, bare), ">= 100 fps", fps >= 100.0),
        Figure("perception", "TSDF integration per view", f["tsdf_integrate_ms_per_view"], "ms"),
        Figure("perception", "surface cloud extraction", f["tsdf_extract_cloud_ms"], "ms"),
        Figure("perception", "one view back-projected (depth_to_cloud)", f["depth_to_cloud_ms"], "ms"),
        Figure("perception", "a whole fused observation (6 views)", f["observe_ms"], "ms"),
    ]


def _detector(r: dict[str, Any]) -> list[Figure]:
    antipodal = r["antipodal_plan_median_s"]
    out = [Figure("policies", "antipodal plan per scene", antipodal, "s")]
    for threads, row in r["threads"].items():
        median = row["median_s"]
        name, base = f"detector inference per cloud, {threads} thread(s)", "antipodal plan, same observations"
        ratio = _ratio(median, antipodal)
        out.append(Figure("policies", name, median, "s", base, antipodal, ratio, "<= 0.5 s", median <= 0.5))
    return out


def _csjo(r: dict[str, Any]) -> list[Figure]:
    out = []
    for threads, row in r["threads"].items():
        median, without = row["median_s"], round(row["median_s"] - row["scorenet_s"], 3)
        name, base = f"C-SJO refinement of 25 grasps, {threads} thread(s)", "the same, ScoreNet a constant"
        ratio = _ratio(median, without)
        out.append(Figure("policies", name, median, "s", base, without, ratio, "<= 2 s", median <= 2.0))
    return out


def _first_build(r: dict[str, Any]) -> list[Figure]:
    one, every = r["one_process"], r["every_core"]
    cold, serial, hit = every["build_s"], one["build_s"], every["cache_hit_s"]
    uses = every["workers"] > 1 and cold < serial
    name = f"first build of {every['objects']} objects, every core"
    return [
        Figure(
            "assets", name, cold, "s", "one build process", serial, _ratio(cold, serial), "every core", uses
        ),
        Figure(
            "assets",
            "cache-hit read of the same objects",
            hit,
            "s",
            "their cold build",
            cold,
            _ratio(hit, cold),
        ),
    ]


def _main_job(r: dict[str, Any]) -> list[Figure]:
    wall = r["wall_s"]
    name = "default graspbench run (objects built)"
    out = [Figure("end to end", name, wall, "s", target="<= 600 s", met=wall <= 600)]
    for policy, row in r.get("time", {}).get("stages", {}).items():
        for stage, share in row["shares_pct"].items():
            out.append(Figure("end to end", f"{policy}: {stage}", share, "% of worker time"))
    return out


def _scaling(r: dict[str, Any]) -> list[Figure]:
    first = r["rows"][0]
    out = []
    for row in r["rows"]:
        name, base = f"trials per second, {row['workers']} worker(s)", f"{first['workers']} worker(s)"
        rate = row["trials_per_s"]
        out.append(
            Figure("end to end", name, rate, "1/s", base, first["trials_per_s"], row["ratio_to_first"])
        )
    return out


def _memory(r: dict[str, Any]) -> list[Figure]:
    out = []
    for name, row in r["processes"].items():
        slope = row["second_half_slope_mb_per_100_trials"]
        head = f"{r['trials']} trials, {name}"
        out.append(Figure("memory", f"{head}: peak resident set", row["peak_mb"], "MB"))
        growth = f"{head}: growth over the second half"
        out.append(
            Figure("memory", growth, slope, "MB / 100 trials", target="flat (< 5)", met=abs(slope) < 5)
        )
    return out


Extract = Callable[[dict[str, Any]], list[Figure]]
# (part, what the suite takes from its results file, whether it is long), in run order. Each part
# runs with its own defaults, so its results file is the one its documented command makes.
PARTS: list[tuple[str, Extract, bool]] = [
    ("physics_overhead", _physics, False),
    ("perception", _perception, False),
    ("detector_inference", _detector, False),
    ("csjo_refine", _csjo, False),
    ("first_build", _first_build, False),
    ("worker_scaling", _scaling, False),
    ("main_job", _main_job, False),
    ("memory", _memory, True),
]


def _markdown(result: dict[str, Any]) -> str:
    machine = result["machine"]
    lines = [
        "# Speed and scale suite",
        "",
        f"`{result['command']}` on {result['date']}: {machine['cpu']}, {machine['cores']} cores, "
        f"{machine['memory_gb']} GB; conditions: {result['conditions']}; {result['suite_s']:.0f} s in all.",
        "",
        "| part | figure | value | baseline (same run) | ratio | target | met |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in result["figures"]:
        base = f"{f['baseline']} ({f['baseline_value']})" if f["baseline"] else ""
        met = {True: "yes", False: "**no**", None: ""}[f["met"]]
        ratio = "" if f["ratio"] is None else f["ratio"]
        value = f"{f['value']} {f['unit']}"
        lines.append(f"| {f['part']} | {f['name']} | {value} | {base} | {ratio} | {f['target']} | {met} |")
    lines += ["", "Why a target is not met, and where the time goes: docs/performance.md.", ""]
    lines += ["Load before each part (1-minute average; other busy processes):", ""]
    for part, load in result["load"].items():
        lines.append(f"- {part}: {load['loadavg_1m']}; {', '.join(load['busy']) or 'none'}")
    return "\n".join(lines) + "\n"


def _read(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--only", nargs="*", choices=[p for p, *_ in PARTS], help="run only these parts")
    parser.add_argument("--long", action="store_true", help="also rerun the long parts (memory: 540 trials)")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    configure_gl()  # exported for every part: some import MuJoCo before they could choose
    figures: list[Figure] = []
    parts: dict[str, dict[str, Any]] = {}
    load: dict[str, dict[str, Any]] = {}
    start = time.perf_counter()
    for name, extract, long in PARTS:
        if args.only and name not in args.only:
            continue
        results_file = RESULTS / f"{name}.json"
        if long and not args.long and not args.only:  # its last results file, said to be so
            parts[name] = {"command": f"python -m benchmarks.{name}", "rerun": False}
            figures += [
                replace(f, part=f"{f.part} (its last run; --long reruns it)")
                for f in extract(_read(results_file))
            ]
            continue
        load[name] = machine_load()
        command = [sys.executable, "-m", f"benchmarks.{name}", "--conditions", args.conditions or "suite"]
        print(f"[suite] python -m benchmarks.{name}", flush=True)
        began = time.perf_counter()
        proc = subprocess.run(command, check=False)
        seconds = round(time.perf_counter() - began, 1)
        parts[name] = {"command": f"python -m benchmarks.{name}", "rerun": True, "seconds": seconds,
                       "rc": proc.returncode}  # fmt: skip
        if proc.returncode != 0:
            print(f"[suite] {name} failed (exit {proc.returncode}); its figures are left out", flush=True)
            continue
        figures += extract(_read(results_file))
    load["end"] = machine_load()
    result = {
        "command": "python -m benchmarks" + (f" --only {' '.join(args.only)}" if args.only else ""),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine_info(("mujoco", "torch", "numpy", "coacd", "ray")),
        "versions": outcome_versions(),
        "conditions": args.conditions or "not stated",
        "suite_s": round(time.perf_counter() - start, 1),
        "parts": parts,
        "load": load,
        "figures": [asdict(f) for f in figures],
    }
    (RESULTS / "suite.json").write_text(json.dumps(result, indent=1) + "\n")
    (RESULTS / "suite.md").write_text(_markdown(result))
    print((RESULTS / "suite.md").read_text())
