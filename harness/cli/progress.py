"""Run progress for people: live bars on a terminal, one plain line per finished job elsewhere.

rich's live display writes only to terminals, so a run logged to a file, a CI log or `nohup`
would show nothing for minutes; there each finished job prints one flushed line instead.
"""

from __future__ import annotations

import sys
from contextlib import AbstractContextManager
from types import TracebackType
from typing import TextIO

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from harness.runner.run import Progress as RunProgress

CAUSES_SHOWN = 4
"""Most frequent causes listed on a progress line (the rest are summed as "other")."""


def clock(seconds: float) -> str:
    """h:mm:ss, or m:ss under an hour."""
    s = max(0, round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def progress_line(p: RunProgress) -> str:
    """One finished job: counts, the policy and scene, what it ended in, causes so far, time."""
    ranked = sorted(p.causes.items(), key=lambda kv: (-kv[1], kv[0]))
    shown = [f"{cause} {n}" for cause, n in ranked[:CAUSES_SHOWN]]
    other = sum(n for _, n in ranked[CAUSES_SHOWN:])
    if other:
        shown.append(f"other {other}")
    eta = p.eta_s
    timing = f"elapsed {clock(p.elapsed_s)}, ETA {clock(eta) if eta is not None else '?'}"
    return (
        f"[{p.done_jobs}/{p.total_jobs}] {p.policy} {p.scene_id}: {', '.join(p.scene_causes)} | "
        f"{p.successes}/{p.attempts} succeeded ({', '.join(shown)}) | {timing}"
    )


class ProgressLines(AbstractContextManager["ProgressLines"]):
    """Writes `progress_line` per job to `stream` (default stdout), flushed at once."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stdout

    def __call__(self, p: RunProgress) -> None:
        print(progress_line(p), file=self.stream, flush=True)

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        return None


class ProgressBars(AbstractContextManager["ProgressBars"]):
    """A live bar per policy on a terminal, with its success count."""

    def __init__(self, console: Console) -> None:
        self._bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            TextColumn("{task.fields[sr]}"),
            console=console,
        )
        self._tasks: dict[str, TaskID] = {}

    def __enter__(self) -> ProgressBars:
        self._bar.__enter__()
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self._bar.__exit__(None, None, None)

    def __call__(self, p: RunProgress) -> None:
        if p.policy not in self._tasks:
            self._tasks[p.policy] = self._bar.add_task(p.policy, total=p.total_jobs, sr="")
        sr = f"SR {p.successes}/{p.attempts}" if p.attempts else ""
        self._bar.update(self._tasks[p.policy], completed=p.done_jobs, sr=sr)


def progress_display(console: Console) -> ProgressBars | ProgressLines:
    """Bars when the console is a terminal, plain lines on stdout otherwise."""
    return ProgressBars(console) if console.is_terminal and sys.stdout.isatty() else ProgressLines()
