"""What else is running: the load average and the busiest other processes, sampled over a second."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

BUSY_SHARE = 0.10
"""A process using at least this share of one core over the sample counts as busy."""


def _cpu_ticks() -> dict[int, tuple[str, int]]:
    """pid -> (command name, user + system clock ticks so far), for every readable process."""
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        name = stat[stat.index("(") + 1 : stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2 :].split()
        out[int(entry.name)] = (name, int(fields[11]) + int(fields[12]))
    return out


def machine_load(sample_s: float = 1.0) -> dict[str, Any]:
    """The 1-minute load average and the processes other than this one busy over `sample_s`
    ("name (pid) 85%"), where /proc can be read (an empty list elsewhere)."""
    load = round(os.getloadavg()[0], 2) if hasattr(os, "getloadavg") else None
    if not Path("/proc/self/stat").exists():
        return {"loadavg_1m": load, "busy": []}
    tick = os.sysconf("SC_CLK_TCK")
    before = _cpu_ticks()
    time.sleep(sample_s)
    after = _cpu_ticks()
    busy = []
    for pid, (name, ticks) in after.items():
        if pid == os.getpid() or pid not in before:
            continue
        share = (ticks - before[pid][1]) / tick / sample_s
        if share >= BUSY_SHARE:
            busy.append((share, f"{name} ({pid}) {share:.0%}"))
    return {"loadavg_1m": load, "busy": [text for _, text in sorted(busy, reverse=True)]}
