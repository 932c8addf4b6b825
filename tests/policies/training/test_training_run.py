"""A training run of a tiny model: exact resume, refused mismatches, a NaN stops it intact."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import torch

from policies.training.run import CHECKPOINT, LOSSES_CSV, SESSIONS, RunSchedule, TrainingError, TrainingRun

SCHEDULE = RunSchedule(epochs=3, steps_per_epoch=4, max_lr=0.05, threads=1, checkpoint_every_s=1e9)


def _model() -> torch.nn.Module:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        return torch.nn.Linear(3, 1)


def _run(out: Path, resume: bool = False, record: dict | None = None) -> TrainingRun:
    model = _model()

    def save(path: Path) -> None:
        torch.save(model.state_dict(), path)

    return TrainingRun(out, model, record or {"data": "x"}, SCHEDULE, "w.pt", save, resume)


def _losses(run: TrainingRun):
    def losses(epoch: int, step: int) -> dict[str, torch.Tensor]:
        g = torch.Generator().manual_seed(epoch * 100 + step)
        x = torch.randn(8, 3, generator=g)
        loss = (run.model(x)[:, 0] - x.sum(1)).square().mean()
        return {"total": loss}

    return losses


def test_a_resumed_run_ends_where_a_straight_one_does(tmp_path: Path) -> None:
    straight = _run(tmp_path / "a")
    straight.run(_losses(straight))
    split = _run(tmp_path / "b")
    split.run(_losses(split), stop_after=5)
    assert (tmp_path / "b" / CHECKPOINT).is_file() and not (tmp_path / "b" / "w.pt").is_file()
    with pytest.raises(TrainingError, match="--resume"):
        _run(tmp_path / "b")
    with pytest.raises(TrainingError, match="another config or data"):
        _run(tmp_path / "b", resume=True, record={"data": "y"})
    resumed = _run(tmp_path / "b", resume=True)
    assert resumed.step == 5
    resumed.run(_losses(resumed))
    a, b = torch.load(tmp_path / "a" / "w.pt"), torch.load(tmp_path / "b" / "w.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    rows = [list(csv.DictReader((tmp_path / d / LOSSES_CSV).open())) for d in ("a", "b")]
    assert [r["total"] for r in rows[0]] == [r["total"] for r in rows[1]] and len(rows[0]) == 12
    assert len((tmp_path / "b" / SESSIONS).read_text().splitlines()) == 2


def test_a_loss_gone_nan_stops_the_run_with_its_checkpoint_intact(tmp_path: Path) -> None:
    run = _run(tmp_path)
    run.run(_losses(run), stop_after=2)

    def broken(epoch: int, step: int) -> dict[str, torch.Tensor]:
        return {"total": run.model(torch.full((1, 3), float("nan"))).sum()}

    with pytest.raises(TrainingError, match="not finite at step 2"):
        run.run(broken)
    assert _run(tmp_path, resume=True).step == 2
