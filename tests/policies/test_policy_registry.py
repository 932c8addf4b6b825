"""Policies by name, by plugin entry point and by "module:attr" spec; errors list what exists."""

from __future__ import annotations

import re
import subprocess
import sys
from importlib import metadata

import numpy as np
import pytest

from policies.antipodal import AntipodalPolicy
from policies.base import Observation, Policy, PolicyError, reset_policy
from policies.grasp import Grasp
from policies.random_policy import RandomPolicy, RandomPolicyConfig
from policies.registry import ENTRY_POINT_GROUP, available_policies, get_policy

BUILT_INS = ("antipodal", "baseline", "baseline+csjo", "pcr", "pcr+csjo", "pcr+csjo-euclidean",
             "pcr+csjo-no-contact", "pcr+csjo-no-score", "pcr+csjo-predicted-mask", "pcr+csjo-unrefined",
             "random")  # fmt: skip


def _fake_plugins(monkeypatch: pytest.MonkeyPatch, **targets: str) -> None:
    eps = [
        metadata.EntryPoint(name=name, value=value, group=ENTRY_POINT_GROUP)
        for name, value in targets.items()
    ]

    def entry_points(*, group: str) -> list[metadata.EntryPoint]:
        return eps if group == ENTRY_POINT_GROUP else []

    monkeypatch.setattr(metadata, "entry_points", entry_points)


def test_builtins_are_listed_and_built() -> None:
    assert {"random", "antipodal"} <= set(available_policies())
    random_policy, antipodal = get_policy("random"), get_policy("antipodal", friction_coef=0.3)
    assert isinstance(random_policy, RandomPolicy) and isinstance(random_policy, Policy)
    assert isinstance(antipodal, AntipodalPolicy) and antipodal.config.friction_coef == 0.3
    assert antipodal.name == "antipodal"
    config = RandomPolicyConfig(num_grasps=3)
    by_config = get_policy("random", config=config)
    assert isinstance(by_config, RandomPolicy) and by_config.config is config


def test_unknown_name_lists_the_available_ones() -> None:
    with pytest.raises(PolicyError, match=re.escape(f"available: {', '.join(BUILT_INS)}")) as info:
        get_policy("gpd")
    assert isinstance(info.value, ValueError)


def test_bad_options_list_the_valid_ones() -> None:
    with pytest.raises(PolicyError, match="num_grasps"):
        get_policy("random", num_grapss=3)
    with pytest.raises(PolicyError, match="num_grasps must be >= 1"):
        get_policy("random", num_grasps=0)


def test_module_attr_spec_builds_classes_factories_and_instances() -> None:
    config = RandomPolicyConfig(num_grasps=2)
    policy = get_policy("policies.random_policy:RandomPolicy", config=config)
    assert isinstance(policy, RandomPolicy) and policy.config is config
    with pytest.raises(PolicyError, match="no attribute"):
        get_policy("policies.random_policy:Nope")
    with pytest.raises(PolicyError, match="cannot import"):
        get_policy("no_such_module_for_graspbench:Policy")
    with pytest.raises(PolicyError, match="not a policy class"):
        get_policy("policies.grasp:MAX_GRASP_WIDTH_M")
    with pytest.raises(PolicyError, match="lacks `name` and `plan`"):
        get_policy(
            "policies.gripper:OrientedBox", centre_m=np.zeros(3), rotation=np.eye(3), half_size_m=np.ones(3)
        )


def test_entry_point_plugins_are_found_and_cannot_shadow_builtins(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_plugins(
        monkeypatch, mine="policies.random_policy:RandomPolicy", random="policies.antipodal:AntipodalPolicy"
    )
    assert available_policies() == tuple(sorted((*BUILT_INS, "mine")))
    assert isinstance(get_policy("mine"), RandomPolicy)
    assert isinstance(get_policy("random"), RandomPolicy)  # the built-in wins


def test_broken_plugin_raises_a_policy_error(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_plugins(monkeypatch, broken="no_such_module_for_graspbench:Policy")
    with pytest.raises(PolicyError, match="failed to load"):
        get_policy("broken")


def test_reset_is_optional() -> None:
    class NoReset:
        name = "no-reset"

        def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
            return []

    assert isinstance(NoReset(), Policy)
    reset_policy(NoReset())
    reset_policy(RandomPolicy())


def test_importing_the_registry_imports_no_policy() -> None:
    heavy = ("policies.antipodal", "scipy")
    code = f"import sys, policies.registry; sys.exit(any(m in sys.modules for m in {heavy!r}))"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
