"""The "add your own policy" example of docs/guide/add-a-policy.md, as a user runs it: by
module:attr spec, from its own folder, through the runner; and its plan on a known cloud."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from runner_setup import run_config

from harness.runner.run import STORE_FILE, run
from harness.store import TrialStore
from policies.base import Policy
from policies.registry import get_policy

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "docs" / "examples"
SPEC = "top_down_policy:TopDownPolicy"
GUIDE = ROOT / "docs" / "guide" / "add-a-policy.md"


@pytest.fixture(autouse=True)
def _examples_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")]))


def test_the_guide_runs_the_example_file_it_shows() -> None:
    guide = GUIDE.read_text()
    assert f"PYTHONPATH=docs/examples graspbench run --policies {SPEC}" in guide
    assert "docs/examples/top_down_policy.py" in guide
    assert (EXAMPLES / "top_down_policy.py").read_text() in guide  # the page shows the file as it is


def test_it_closes_across_the_narrow_side_of_the_top() -> None:
    policy = get_policy(SPEC)
    assert isinstance(policy, Policy)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-0.04, 0.04, 4000), rng.uniform(-0.015, 0.015, 4000)  # an 8 x 3 cm top face
    cloud = np.column_stack([x + 0.1, y, np.full(4000, 0.12)])
    normals = np.tile([0.0, 0.0, 1.0], (4000, 1))
    (grasp,) = policy.plan({"cloud": cloud, "normals": normals}, rng)
    assert abs(grasp.rotation[:, 1] @ [0.0, 1.0, 0.0]) > 0.99  # closing along y, the 3 cm side
    np.testing.assert_allclose(grasp.rotation[:, 0], [0.0, 0.0, -1.0])
    assert grasp.width_m == pytest.approx(0.03 + 0.01, abs=0.002)
    np.testing.assert_allclose(grasp.translation, [0.1, 0.0, 0.12], atol=0.002)


@pytest.mark.slow
def test_the_example_runs_end_to_end_in_the_runner(tmp_path: Path) -> None:
    run(run_config(tmp_path / "run", 1, (SPEC,), objects=2, in_process=True))
    with TrialStore(tmp_path / "run" / STORE_FILE) as store:
        records = store.records(SPEC)
    assert len(records) == 6 and all(r.grasp is not None for r in records)
    assert sum(r.success for r in records) >= 1  # 5 cm boxes: a top-down grasp holds some
