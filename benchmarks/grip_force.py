"""The 2F-85's static grip force measured in the harness's own configuration, against its setting.

For each grip-force setting (the datasheet's 20 and 235 N ends, Menagerie's own 38.5 N and the
harness default) and each probe width, `harness.sim.grip_force.measure_squeeze_force` closes the
bare gripper on a rigid box with the harness's solver settings and gravity off, and reads the pad
normal forces; then again with the finger linkage's torsion springs off (Menagerie gives the spring
links stiffness 0.05 about springref 2.62 rad), which shows what of the force does not come from
the setting. Writes benchmarks/results/grip_force.json and .md.

Run:  python -m benchmarks.grip_force
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from benchmarks.machine import machine_info
from harness.sim.grip_force import (
    DEFAULT_GRIP_FORCE_N,
    GRIP_FORCE_RANGE_N,
    MENAGERIE_FORCE_CAP,
    PAD_FORCE_PER_TENDON_UNIT,
    measure_squeeze_force,
)
from harness.sim.robot import gripper_spec

RESULTS = Path(__file__).parent / "results"
WIDTHS_M = (0.02, 0.05, 0.08)
MENAGERIE_N = round(MENAGERIE_FORCE_CAP * PAD_FORCE_PER_TENDON_UNIT, 1)
SETTINGS_N = (GRIP_FORCE_RANGE_N[0], MENAGERIE_N, DEFAULT_GRIP_FORCE_N, GRIP_FORCE_RANGE_N[1])


def _without_springs(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    for joint in spec.joints:
        joint.stiffness = np.zeros_like(np.asarray(joint.stiffness))
    return spec


def measure() -> list[dict[str, Any]]:
    rows = []
    for setting in SETTINGS_N:
        for width in WIDTHS_M:
            left, right = measure_squeeze_force(gripper_spec(setting), width)
            bare = sum(measure_squeeze_force(_without_springs(gripper_spec(setting)), width)) / 2.0
            mean = (left + right) / 2.0
            rows.append({"setting_n": setting, "width_m": width, "left_n": round(left, 2),
                         "right_n": round(right, 2), "error": round(mean / setting - 1.0, 4),
                         "springs_off_n": round(bare, 2)})  # fmt: skip
    return rows


def markdown(rows: list[dict[str, Any]], machine: dict[str, Any]) -> str:
    lines = [
        "# Static grip force of the 2F-85, measured against its setting",
        "",
        "Command: `python -m benchmarks.grip_force`. The bare gripper closed at full ctrl on a rigid "
        "box with the harness's solver settings and gravity off (harness/sim/grip_force.py); pad "
        f"normal force per side. Default {DEFAULT_GRIP_FORCE_N} N; Menagerie's own servo cap gives "
        f"{MENAGERIE_N} N. Machine: {machine['cpu']}, {machine['cores']} cores.",
        "",
        "| setting N | box width mm | left N | right N | mean vs setting | springs off N |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['setting_n']} | {1000 * r['width_m']:.0f} | {r['left_n']:.1f} | {r['right_n']:.1f} "
            f"| {100 * r['error']:+.1f} % | {r['springs_off_n']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    rows = measure()
    machine = machine_info()
    (RESULTS / "grip_force.json").write_text(
        json.dumps({"command": "python -m benchmarks.grip_force", "machine": machine, "rows": rows}, indent=1)
        + "\n",
        encoding="utf-8",
    )
    report = markdown(rows, machine)
    (RESULTS / "grip_force.md").write_text(report, encoding="utf-8")
    print(report)


if __name__ == "__main__":
    main()
