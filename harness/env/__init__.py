"""Gymnasium grasp environments; importing this package registers them (and nothing else does).

    import gymnasium as gym
    import harness.env  # registers graspbench/IsolatedGrasp-v0 and graspbench/ClutterGrasp-v0
    env = gym.make("graspbench/ClutterGrasp-v0", config=EnvConfig(...))

Entry points are strings, so registering imports neither MuJoCo scenes nor the asset pipeline;
they choose the GL backend (harness.headless) before importing the classes, which live in
`harness.env.grasp_env`. `import harness` alone registers nothing.
"""

from __future__ import annotations

import gymnasium

ISOLATED_ID = "graspbench/IsolatedGrasp-v0"
CLUTTER_ID = "graspbench/ClutterGrasp-v0"
ENTRY_POINTS = {
    ISOLATED_ID: "harness.env.entry:isolated",
    CLUTTER_ID: "harness.env.entry:clutter",
}


def register_envs() -> None:
    """Register both envs with Gymnasium; idempotent (ids already registered are left alone)."""
    for env_id, entry_point in ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)


register_envs()
