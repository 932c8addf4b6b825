"""The shared training schedule: one set of fields, speed kept out of a run's identity."""

from __future__ import annotations

from policies.csjo.train import CsjoTrainConfig
from policies.learned.train import TrainConfig
from policies.training.schedule import TrainingSchedule


def test_both_trainers_share_the_schedule_with_their_own_defaults() -> None:
    assert issubclass(TrainConfig, TrainingSchedule) and issubclass(CsjoTrainConfig, TrainingSchedule)
    assert (TrainConfig().epochs, TrainConfig().batch_size) == (12, 2)
    assert (CsjoTrainConfig().epochs, CsjoTrainConfig().batch_size) == (20, 8)


def test_speed_is_not_identity_and_the_schedule_counts_steps() -> None:
    fast, slow = TrainingSchedule(threads=1, checkpoint_every_s=10.0), TrainingSchedule(threads=2)
    assert fast.to_json() == slow.to_json() and "threads" not in fast.to_json()
    assert TrainingSchedule(epochs=3, batch_size=4).run_schedule(10).total_steps == 9  # ceil(10 / 4) x 3
    assert TrainConfig(threads=1).to_json() == TrainConfig(threads=4).to_json()
