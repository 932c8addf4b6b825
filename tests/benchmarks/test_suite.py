"""The benchmark suite: figures with their same-run baselines and targets, and the load sampler."""

from __future__ import annotations

import subprocess
import sys

from benchmarks.machine_load import machine_load
from benchmarks.suite import PARTS, _csjo, _markdown, _physics


def test_figures_carry_their_baseline_ratio_and_target() -> None:
    physics = {"results": {"arm/1": {"ratio": 1.35}, "floating/5": {"ratio": 1.1}}}
    arm, floating = _physics(physics)
    assert (arm.ratio, arm.baseline_value, arm.met) == (1.35, 1.0, False)
    assert floating.met is True and "floating/5" in floating.name
    [one] = _csjo({"threads": {"1": {"median_s": 3.0, "scorenet_s": 1.0}}})
    assert (one.baseline_value, one.ratio, one.met) == (2.0, 1.5, False)


def test_the_markdown_table_shows_every_figure_and_the_load() -> None:
    figures = [f.__dict__ for f in _physics({"results": {"arm/1": {"ratio": 1.2}}})]
    result = {
        "command": "python -m benchmarks", "date": "2026-12-18 12:00 UTC", "conditions": "quiet",
        "machine": {"cpu": "x", "cores": 2, "memory_gb": 24}, "suite_s": 10.0, "figures": figures,
        "load": {"physics_overhead": {"loadavg_1m": 0.1, "busy": []}},
    }  # fmt: skip
    text = _markdown(result)
    assert "| physics_overhead | harness attempt / raw mj_step, arm/1 objects | 1.2 x |" in text
    assert "| 1.2 | <= 1.3 | yes |" in text and "- physics_overhead: 0.1; none" in text


def test_every_part_is_a_benchmark_module() -> None:
    import importlib  # noqa: PLC0415

    for name, _, _ in PARTS:
        assert callable(importlib.import_module(f"benchmarks.{name}").main)


def test_machine_load_names_a_busy_process() -> None:
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        load = machine_load(sample_s=1.0)
    finally:
        spinner.kill()
        spinner.wait()
    assert any(f"({spinner.pid})" in line for line in load["busy"])
