"""Policies by name: the built-ins, third-party plugins, and explicit "module:attr" specs.

A plugin package advertises a policy in its metadata, under the entry-point group
`graspbench.policies` (pyproject: `[project.entry-points."graspbench.policies"] mine = "pkg.mod:Cls"`),
so the harness can run it by name without importing it by hand. Built-in names win over plugins
of the same name, so a plugin cannot silently replace a baseline. Modules are imported only when
a policy is built: importing this registry costs nothing.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from importlib import metadata
from typing import Any

from policies.base import Policy, PolicyError

ENTRY_POINT_GROUP = "graspbench.policies"
_DETECTOR = ("policies.learned.policy", "DetectorPolicy", "DetectorPolicyConfig")
_CSJO = ("policies.csjo.policy", "CsjoPolicy", "CsjoPolicyConfig")
# The paper's Table 2 variants of pcr+csjo, by name.
_CSJO_VARIANTS: Mapping[str, Mapping[str, Any]] = {
    "no-contact": {"ablation": "no-contact"},
    "no-score": {"ablation": "no-score"},
    "euclidean": {"ablation": "euclidean"},
    "predicted-mask": {"mask": "predicted"},
    # The control: the same detector, grasp choice and crops, no step taken (isolates the refinement).
    "unrefined": {"iterations": 0},
}
# Built-in name -> (module, policy class, config class, default options); resolved lazily. The
# learned ones are the same detector with the shipped weights of that name, refined by C-SJO for
# the `+csjo` names.
_BUILTINS: Mapping[str, tuple[str, str, str, Mapping[str, Any]]] = {
    "random": ("policies.random_policy", "RandomPolicy", "RandomPolicyConfig", {}),
    "antipodal": ("policies.antipodal", "AntipodalPolicy", "AntipodalConfig", {}),
    "baseline": (*_DETECTOR, {"weights": "baseline"}),
    "pcr": (*_DETECTOR, {"weights": "pcr"}),
    "baseline+csjo": (*_CSJO, {"detector": "baseline"}),
    "pcr+csjo": (*_CSJO, {"detector": "pcr"}),
    **{
        f"pcr+csjo-{name}": (*_CSJO, {"detector": "pcr", **options})
        for name, options in _CSJO_VARIANTS.items()
    },
}


def available_policies() -> tuple[str, ...]:
    """Built-in and installed plugin names, sorted (specs "module:attr" are always accepted too)."""
    return tuple(sorted(set(_BUILTINS) | set(_plugin_entry_points())))


def get_policy(name_or_spec: str, **kwargs: Any) -> Policy:
    """Build a policy.

    Args:
        name_or_spec: a built-in name ("random", "antipodal", "baseline", "pcr"), a plugin name from the
            `graspbench.policies` entry points, or "package.module:attr" where attr is a policy
            class, a factory returning a policy, or a policy instance (then no kwargs).
        kwargs: for built-ins, fields of the policy's config dataclass (or `config=` itself) and
            `gripper=`; otherwise passed to the class or factory unchanged.

    Raises:
        PolicyError (a ValueError): unknown name, unimportable spec, bad kwargs, or an object that
            is not a policy.
    """
    if name_or_spec in _BUILTINS:
        return _build_builtin(name_or_spec, kwargs)
    plugins = _plugin_entry_points()
    if name_or_spec in plugins:
        try:
            target = plugins[name_or_spec].load()
        except Exception as exc:  # a broken plugin must not take the registry down with it
            raise PolicyError(f"policy plugin {name_or_spec!r} failed to load: {exc!r}") from exc
        return _instantiate(target, kwargs, name_or_spec)
    if ":" in name_or_spec:
        return _instantiate(_load_spec(name_or_spec), kwargs, name_or_spec)
    raise PolicyError(
        f"unknown policy {name_or_spec!r}; available: {', '.join(available_policies())} "
        f"(or a 'package.module:attr' spec)"
    )


def _plugin_entry_points() -> dict[str, metadata.EntryPoint]:
    """Installed plugins by name; the first distribution found wins a duplicated name."""
    found: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(ep.name, ep)
    return found


def _load_spec(spec: str) -> object:
    module_name, _, attr_path = spec.partition(":")
    if not module_name or not attr_path:
        raise PolicyError(f"policy spec {spec!r} must look like 'package.module:attr'")
    try:
        target: object = importlib.import_module(module_name)
    except ImportError as exc:
        raise PolicyError(f"policy spec {spec!r}: cannot import {module_name!r}: {exc}") from exc
    for part in attr_path.split("."):
        if not hasattr(target, part):
            raise PolicyError(f"policy spec {spec!r}: {module_name!r} has no attribute {attr_path!r}")
        target = getattr(target, part)
    return target


def _instantiate(target: object, kwargs: dict[str, Any], what: str) -> Policy:
    """A policy from a class, a factory, or an instance."""
    if not isinstance(target, type) and isinstance(target, Policy):
        if kwargs:
            raise PolicyError(f"{what!r} is a policy instance; it takes no arguments, got {sorted(kwargs)}")
        return target
    if not callable(target):
        raise PolicyError(f"{what!r} resolves to {type(target).__name__}, not a policy class or factory")
    factory: Callable[..., object] = target
    try:
        policy = factory(**kwargs)
    except TypeError as exc:
        raise PolicyError(f"cannot build policy {what!r} with {sorted(kwargs)}: {exc}") from exc
    if not isinstance(policy, Policy):
        raise PolicyError(f"{what!r} built a {type(policy).__name__}, which lacks `name` and `plan`")
    return policy


def _build_builtin(name: str, kwargs: dict[str, Any]) -> Policy:
    """Built-ins take their config fields as kwargs: `get_policy("antipodal", friction_coef=0.3)`."""
    module_name, class_name, config_name, defaults = _BUILTINS[name]
    module = importlib.import_module(module_name)
    policy_cls, config_cls = getattr(module, class_name), getattr(module, config_name)
    options = dict(kwargs)
    extra: dict[str, Any] = {}
    if "gripper" in options:
        extra["gripper"] = options.pop("gripper")
    if "config" in options:
        if options.keys() != {"config"}:
            raise PolicyError(f"pass either config= or config fields to {name!r}, not both")
        return policy_cls(config=options["config"], **extra)
    fields = {f.name for f in dataclasses.fields(config_cls)}
    unknown = sorted(set(options) - fields)
    if unknown:
        raise PolicyError(
            f"{name!r} has no option(s) {unknown}; options: {', '.join(sorted(fields))}, gripper"
        )
    try:
        config = config_cls(**{**defaults, **options})
    except (TypeError, ValueError) as exc:
        raise PolicyError(f"invalid {name!r} options {options}: {exc}") from exc
    return policy_cls(config=config, **extra)
