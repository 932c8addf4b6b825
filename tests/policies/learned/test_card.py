"""Shipping a run: weights, loss curve and a model card whose numbers come from the run itself."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from synthetic import SyntheticScenes
from test_detector import TINY

from policies.learned import card
from policies.learned.checkpoint import WeightsError, load_detector
from policies.learned.reference import detector_reference, load_reference
from policies.learned.train import SESSIONS, TrainConfig, Trainer


def test_ship_copies_the_weights_and_writes_a_card_from_the_run(tmp_path: Path) -> None:
    run, dest = tmp_path / "run", tmp_path / "weights"
    config = TrainConfig(detector=TINY, epochs=2, batch_size=1, augment=False, pcr=True, threads=1)
    with pytest.raises(WeightsError, match="has not finished"):
        card.ship(run, "tiny", dest)
    trainer = Trainer(config, SyntheticScenes(TINY.n_points, count=2), run)
    trainer.run()
    weights, text_path = card.ship(run, "tiny", dest)
    assert load_detector(weights).config == TINY
    assert (dest / "tiny_losses.png").is_file()
    stored = load_reference(dest / "tiny_reference.npz")  # what the weights compute, for later replay
    again = detector_reference(load_detector(weights))
    assert stored.keys() == again.keys() and all(np.array_equal(stored[k], again[k]) for k in stored)
    text = text_path.read_text()
    assert "L_grasp + 0.1 x L_PCR" in text and "4 steps of batch 1" in text
    assert trainer.scenes.digest() in text
    assert "graspbench train detector --pcr --epochs 2 --seed 0 --out runs/tiny" in text
    session = json.loads((run / SESSIONS).read_text().splitlines()[0])
    assert session["from_step"] == 0 and session["cpu"] in text


def test_ship_refuses_weights_too_large_to_commit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    Trainer(
        TrainConfig(detector=TINY, epochs=1, batch_size=1, threads=1), SyntheticScenes(TINY.n_points), run
    ).run()
    monkeypatch.setattr(card, "MAX_WEIGHTS_BYTES", 10)
    with pytest.raises(WeightsError, match="over the"):
        card.ship(run, "tiny", tmp_path / "weights")


def test_results_replace_the_cards_results_section_only() -> None:
    text = "# Model card\n\n## Training\n\nrows\n\n## Results\n\nlinked, not measured\n"
    updated = card.with_results(text, ["| split | AP |", "|---|---|", "| seen | 12.3 |"])
    assert updated.startswith("# Model card\n\n## Training\n\nrows\n\n## Results\n")
    assert "linked, not measured" not in updated and updated.endswith("| seen | 12.3 |\n")
    assert card.with_results(updated, ["again"]).count("## Results") == 1
