"""Training on a synthetic scene: the loss falls, resume is exact, weights load or fail clearly."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import torch
from synthetic import SyntheticScenes
from test_detector import TINY

from policies.learned.checkpoint import WeightsError, load_detector, save_weights
from policies.learned.train import CHECKPOINT, LOSSES_CSV, WEIGHTS, TrainConfig, Trainer, TrainingError


def _config(**overrides) -> TrainConfig:
    return TrainConfig(**{"detector": TINY, "epochs": 1, "batch_size": 1, "augment": False, **overrides})


def _losses(out: Path) -> list[dict[str, str]]:
    return list(csv.DictReader((out / LOSSES_CSV).open()))


def test_loss_falls_when_overfitting_one_scene_with_pcr(tmp_path: Path) -> None:
    config = _config(epochs=60, pcr=True, max_lr=3e-3, threads=1)
    weights = Trainer(config, SyntheticScenes(TINY.n_points), tmp_path).run()
    rows = _losses(tmp_path)
    assert len(rows) == 60 and weights.is_file() and (tmp_path / "losses.png").is_file()
    first = sum(float(r["total"]) for r in rows[:5]) / 5
    last = sum(float(r["total"]) for r in rows[-5:]) / 5
    assert last < 0.7 * first, (first, last)
    assert {"pcr_antipodal", "pcr_collision", "pcr_surface", "objectness", "view_reg"} <= set(rows[0])


def test_resume_continues_exactly(tmp_path: Path) -> None:
    config = _config(epochs=3, threads=1)
    scenes = SyntheticScenes(TINY.n_points, count=2)
    straight = tmp_path / "straight"
    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    rng_state = torch.random.get_rng_state()
    Trainer(config, scenes, straight).run()
    # The run leaves the process as it found it: threads, deterministic mode and torch's RNG.
    assert torch.get_num_threads() == threads
    assert torch.are_deterministic_algorithms_enabled() == deterministic
    assert torch.equal(torch.random.get_rng_state(), rng_state)
    split = tmp_path / "split"
    Trainer(config, scenes, split).run(stop_after=2)
    assert (split / CHECKPOINT).is_file() and not (split / WEIGHTS).is_file()
    with pytest.raises(TrainingError, match="--resume"):
        Trainer(config, scenes, split)
    with pytest.raises(TrainingError, match="another config"):
        Trainer(_config(epochs=4, threads=1), scenes, split, resume=True)
    Trainer(config, scenes, split, resume=True).run()
    a, b = load_detector(straight / WEIGHTS), load_detector(split / WEIGHTS)
    for (name, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items(), strict=True):
        torch.testing.assert_close(x, y, rtol=0, atol=0, msg=name)
    drop = ("seconds",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in _losses(straight)] == [
        {k: v for k, v in r.items() if k not in drop} for r in _losses(split)
    ]


def test_weights_reproduce_predictions_and_bad_files_name_themselves(tmp_path: Path) -> None:
    torch.manual_seed(0)
    from policies.learned.detector import GraspDetector  # noqa: PLC0415

    model = GraspDetector(TINY).eval()
    path = tmp_path / "w.pt"
    save_weights(model, path)
    points = torch.rand(1, TINY.n_points, 3) * 0.2
    normals = torch.nn.functional.normalize(torch.randn(1, TINY.n_points, 3), dim=-1)
    with torch.no_grad():
        torch.testing.assert_close(load_detector(path)(points, normals).score, model(points, normals).score)
    with pytest.raises(WeightsError, match="does not exist"):
        load_detector(tmp_path / "missing.pt")
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(WeightsError, match=r"truncated\.pt cannot be read"):
        load_detector(truncated)
    other = tmp_path / "other.pt"
    save_weights(GraspDetector(TINY.__class__(**{**TINY.__dict__, "feature_dim": 8})), other)
    state = torch.load(other, weights_only=True)
    state["config"] = TINY.to_json()
    torch.save(state, other)
    with pytest.raises(WeightsError, match="do not fit the detector"):
        load_detector(other)
