"""Jobs for the worker pool tests: no simulation, only what the pool must survive."""

from __future__ import annotations

import os
import time


class Doubler:
    """Runs a job by doubling it; job -1 kills the worker mid-job, job -2 sleeps for a minute, job -3
    answers the worker's OMP_NUM_THREADS, job -4 raises."""

    def __init__(self, payload: object) -> None:
        if payload == "fail":
            raise RuntimeError("cannot build the runner")
        self.pid = os.getpid()

    def run(self, job: int) -> tuple[int, int]:
        if job == -1:
            os._exit(7)
        if job == -2:
            time.sleep(60)
        if job == -3:
            return int(os.environ["OMP_NUM_THREADS"]), self.pid
        if job == -4:
            raise RuntimeError("job -4 raised")
        return job * 2, self.pid


def make(payload: object) -> Doubler:
    return Doubler(payload)
