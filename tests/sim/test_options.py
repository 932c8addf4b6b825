"""SimOptions reach the compiled model; check_stable names MuJoCo's warnings."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from harness.errors import ConfigError
from harness.sim.options import SimOptions
from harness.sim.stability import check_stable


def _hinge_spec(options: SimOptions) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    options.apply(spec)
    body = spec.worldbody.add_body(name="link")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, range=[-3.2, 3.2])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    return spec


def test_defaults_reach_compiled_model() -> None:
    model = _hinge_spec(SimOptions()).compile()
    assert model.opt.timestep == pytest.approx(SimOptions().timestep_s) == pytest.approx(0.001)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == pytest.approx(10.0)
    assert model.opt.noslip_iterations == 0
    assert model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
    np.testing.assert_allclose(model.opt.gravity, [0.0, 0.0, -9.81])


def test_hinge_range_is_radians() -> None:
    model = _hinge_spec(SimOptions()).compile()
    np.testing.assert_allclose(model.jnt_range[0], [-3.2, 3.2])


def test_custom_values_and_sleep_off() -> None:
    options = SimOptions(
        timestep_s=0.005,
        integrator="rk4",
        cone="pyramidal",
        impratio=1.0,
        noslip_iterations=3,
        sleep=False,
        gravity_m_s2=(0.0, 0.0, -1.62),
    )
    spec = _hinge_spec(SimOptions())
    options.apply(spec)  # re-applying overrides, including clearing the sleep bit
    model = spec.compile()
    assert model.opt.timestep == pytest.approx(0.005)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert model.opt.noslip_iterations == 3
    assert not model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
    assert model.opt.gravity[2] == pytest.approx(-1.62)


def test_invalid_integrator_lists_choices() -> None:
    with pytest.raises(ConfigError, match="euler, implicit, implicitfast, rk4"):
        SimOptions(integrator="semi-implicit")


@pytest.mark.parametrize(
    "changes", [{"cone": "round"}, {"timestep_s": 0.0}, {"impratio": 0.5}, {"noslip_iterations": -1}]
)
def test_invalid_values_raise(changes: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        SimOptions(**changes)  # type: ignore[arg-type]


def test_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        SimOptions().timestep_s = 0.01  # type: ignore[misc]


def _ball() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    SimOptions().apply(spec)
    body = spec.worldbody.add_body(name="ball")
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_check_stable_healthy_free_fall() -> None:
    model, data = _ball()
    mujoco.mj_step(model, data, 100)
    assert check_stable(model, data) is None


def test_check_stable_names_warning(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    model, data = _ball()
    data.qvel[:] = 1e20
    mujoco.mj_step(model, data)
    reason = check_stable(model, data)
    assert reason is not None and "mjWARN_BADQVEL" in reason


def test_check_stable_non_finite_state() -> None:
    model, data = _ball()
    data.qpos[0] = np.nan
    reason = check_stable(model, data)
    assert reason is not None and "qpos" in reason
