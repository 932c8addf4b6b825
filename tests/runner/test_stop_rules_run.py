"""The stop rules through the runner and the metrics, with a policy that never proposes a grasp."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from runner_setup import run_config

from harness.protocols.protocols import CLUTTER_MAX_ATTEMPTS, ProtocolScale
from harness.report.metrics import clutter_metrics
from harness.runner.run import STORE_FILE, run
from harness.store import TrialStore

NOTHING = "runner_policies:Nothing"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("protocol", "records", "attempts"), [("cluttered", CLUTTER_MAX_ATTEMPTS, 10), ("vgn-pile", 1, 0)]
)
def test_no_grasp_under_each_rule(tmp_path: Path, protocol: str, records: int, attempts: int) -> None:
    config = replace(
        run_config(tmp_path / protocol, 1, (NOTHING,), protocol=protocol, objects=5, in_process=True),
        scale=ProtocolScale(scenes=1),
    )
    run(config)
    with TrialStore(tmp_path / protocol / STORE_FILE) as store:
        got = store.records(NOTHING)
    assert [r.outcome.cause.value for r in got] == ["no_grasp"] * records
    assert [r.extra["scene_done"] for r in got] == [False] * (records - 1) + [True]
    metrics = clutter_metrics(got)
    assert (metrics.sr.k, metrics.sr.n, metrics.no_grasp) == (0, attempts, records)
