"""check_stable: silent on a healthy simulation, names what is wrong on a broken one."""

from __future__ import annotations

import mujoco
import numpy as np

from harness.sim.stability import StabilityWatch, check_stable

_BALL = "<mujoco><worldbody><body><freejoint/><geom size='0.05'/></body></worldbody></mujoco>"


def _ball() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(_BALL)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    return model, data


def test_a_falling_ball_is_stable() -> None:
    model, data = _ball()
    assert check_stable(model, data) is None


def test_non_finite_state_is_named() -> None:
    model, data = _ball()
    data.qvel[2] = np.nan
    data.qacc[0] = np.inf
    assert check_stable(model, data) == "non-finite qvel; non-finite qacc"


def test_huge_finite_values_are_not_flagged() -> None:
    model, data = _ball()
    data.qpos[:2] = 1e308  # finite, however large
    assert check_stable(model, data) is None


def test_a_mujoco_warning_is_named_with_its_count() -> None:
    model, data = _ball()
    data.qacc[:] = 1e12  # MuJoCo's own check flags this, resets the state and counts a warning
    data.qvel[:] = 1e12
    mujoco.mj_step(model, data)
    reason = check_stable(model, data)
    assert reason is not None and "mjWARN_BADQ" in reason and "x1" in reason


def test_a_watch_gives_check_stables_answer_as_the_data_changes() -> None:
    """The watch looks its arrays up once: they must stay views of the data across steps."""
    model, data = _ball()
    watch = StabilityWatch(data)
    for _ in range(20):
        mujoco.mj_step(model, data)
        assert watch.check() is None
    data.qvel[2] = np.nan
    assert watch.check() == check_stable(model, data) == "non-finite qvel"
    mujoco.mj_resetData(model, data)
    assert watch.check() is None
    data.qacc[:] = 1e12
    data.qvel[:] = 1e12
    mujoco.mj_step(model, data)
    assert watch.check() == check_stable(model, data) and "mjWARN_BADQ" in (watch.check() or "")
