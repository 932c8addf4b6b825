"""`graspbench train contactnet|scorenet` end to end on a small split: weights, records, resume."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from harness.cli import main
from policies.csjo.weights import load_net


@pytest.mark.parametrize("net", ["contactnet", "scorenet"])
def test_a_short_run_writes_loadable_weights_and_its_records(
    small_split: tuple[Any, Path], tmp_path: Path, net: str
) -> None:
    _, data = small_split
    out = tmp_path / net
    args = ["train", net, "--data", str(data), "--out", str(out), "--epochs", "1", "--max-crops", "2",
            "--grasps-per-crop", "4", "--threads", "1"]  # fmt: skip
    assert main(args) == 0
    load_net(net, out / f"{net}.pt")  # type: ignore[arg-type]
    record = json.loads((out / "train_config.json").read_text())
    assert record["train"]["net"] == net and len(record["data_sha256"]) == 64
    assert (out / "losses.png").is_file() and (out / "sessions.jsonl").is_file()
    assert main([*args, "--resume"]) == 0  # a finished run resumes to nothing more
    shipped = tmp_path / "shipped"
    assert main(["train", "ship", "--out", str(out), "--name", net, "--dest", str(shipped)]) == 0
    card = (shipped / f"{net}.md").read_text()
    assert record["data_sha256"] in card and f"graspbench train {net}" in card
    load_net(net, shipped / f"{net}.pt")  # type: ignore[arg-type]
    assert (shipped / f"{net}_losses.png").is_file()
    assert main(["train", "ship", "--out", str(out), "--name", "baseline", "--dest", str(shipped)]) == 2
    assert main([*args[:-2], "--threads", "1", "--epochs", "2", "--resume"]) == 2
