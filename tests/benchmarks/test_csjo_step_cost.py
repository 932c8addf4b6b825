"""The step-cost benchmark's operation counts: a step's operations by phase, and a stubbed network's
operations gone from them."""

from __future__ import annotations

from benchmarks.csjo_step_cost import operations_per_step


def test_a_step_counts_by_phase_and_a_constant_scorenet_takes_its_operations_out() -> None:
    full, stubbed = operations_per_step("untrained"), operations_per_step("untrained", "scorenet")
    assert full["forward"] > 0 and full["backward"] > 0 and full["optimiser"] > 0
    assert full["total"] == full["forward"] + full["backward"] + full["optimiser"]
    assert stubbed["forward"] < full["forward"] and stubbed["backward"] < full["backward"]
    assert stubbed["optimiser"] == full["optimiser"]  # the same parameters, the same Adam
