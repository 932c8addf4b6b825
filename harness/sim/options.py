"""The physics settings every model in the project is compiled with.

One frozen dataclass, applied to an `mujoco.MjSpec` before compiling, so that scenes, stable-pose
drops and grasp trials all simulate under the same solver, timestep and contact model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from harness.errors import ConfigError

INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
CONES: dict[str, mujoco.mjtCone] = {
    "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
}
# impratio < 1 makes friction softer than the normal force, which MuJoCo does not intend.
MIN_IMPRATIO = 1.0


def _choices(options: dict[str, object]) -> str:
    return ", ".join(sorted(options))


@dataclass(frozen=True)
class SimOptions:
    """Solver and world settings, SI units in the field names.

    Attributes:
        timestep_s: physics step, 1 ms. At 2 ms a 0.5 kg cylinder crept 3.0 mm along the 2F-85's
            pads through a wrist shake (the pads' contact cannot be stiffer than 2 timesteps); at
            1 ms with the pads at solref 0.002 it moves under 1 mm (tests/execution). Coarser steps
            may be chosen per run for speed.
        integrator: one of `INTEGRATORS`. implicitfast damps the stiff position actuators of the
            arm and gripper stably at a cost close to Euler.
        cone: friction cone, one of `CONES`. Elliptic: with impratio 10 a held mug slipped 0.6 mm
            in a 1 s hold versus 14.6 mm with MuJoCo's default pyramidal cone, at the same speed.
        impratio: frictional-to-normal constraint impedance ratio; 10 makes static friction stiff
            enough to hold (see `cone`). Must be >= 1.
        noslip_iterations: post-solver no-slip iterations. 0: elliptic + impratio 10 already
            holds; 3-5 removes the last 0.6 mm of slip for heavy, low-force grasps at 1.5-3x cost.
        sleep: island sleeping. Resting clutter stops being simulated, which took 5 objects from
            0.38 s to 0.105 s per trial; touching a sleeping body wakes it.
        gravity_m_s2: gravity vector, world frame, shape (3,).
    """

    timestep_s: float = 0.001
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 0
    sleep: bool = True
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, -9.81)

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"integrator {self.integrator!r} is not one of: {_choices(dict(INTEGRATORS))}")
        if self.cone not in CONES:
            raise ConfigError(f"cone {self.cone!r} is not one of: {_choices(dict(CONES))}")
        if not (math.isfinite(self.timestep_s) and self.timestep_s > 0):
            raise ConfigError(f"timestep_s {self.timestep_s} must be a positive number of seconds")
        if not (math.isfinite(self.impratio) and self.impratio >= MIN_IMPRATIO):
            raise ConfigError(f"impratio {self.impratio} must be >= {MIN_IMPRATIO:g}")
        if self.noslip_iterations < 0:
            raise ConfigError(f"noslip_iterations {self.noslip_iterations} must be >= 0")
        if len(self.gravity_m_s2) != 3 or not all(math.isfinite(g) for g in self.gravity_m_s2):
            raise ConfigError(f"gravity_m_s2 {self.gravity_m_s2} must be three finite numbers")

    def apply(self, spec: mujoco.MjSpec) -> None:
        """Write these settings into `spec` (in place), before `spec.compile()`.

        Also sets `spec.compiler.degree = False`: MjSpec defaults to degrees, which silently turns
        a hinge range of [-3.2, 3.2] into +-3.2 degrees; the project uses radians throughout.
        """
        spec.compiler.degree = False
        option = spec.option
        option.timestep = self.timestep_s
        option.integrator = INTEGRATORS[self.integrator]
        option.cone = CONES[self.cone]
        option.impratio = self.impratio
        option.noslip_iterations = self.noslip_iterations
        option.gravity = np.asarray(self.gravity_m_s2, dtype=np.float64)
        sleep_bit = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        if self.sleep:
            option.enableflags |= sleep_bit
        else:
            option.enableflags &= ~sleep_bit
