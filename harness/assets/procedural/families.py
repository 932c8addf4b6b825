"""The registry of procedural families: every household and adversarial generator by name."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from harness.assets.procedural.adversarial import adversarial_families
from harness.assets.procedural.family import Family, FamilyKind
from harness.assets.procedural.household import household_families
from harness.errors import ConfigError


def build_registry() -> Mapping[str, Family]:
    """Read-only name -> Family map of all families; fails loudly if two share a name."""
    registry: dict[str, Family] = {}
    for family in (*household_families(), *adversarial_families()):
        if family.name in registry:
            raise ValueError(f"duplicate procedural family name {family.name!r}")
        registry[family.name] = family
    return MappingProxyType(registry)


#: Every procedural family by name (read-only; building it only creates small dataclasses).
FAMILIES: Mapping[str, Family] = build_registry()


def get_family(name: str) -> Family:
    """The family called `name`; ConfigError listing the valid names otherwise."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise ConfigError(
            f"unknown procedural family {name!r}; valid families: {', '.join(sorted(FAMILIES))}"
        ) from None


def family_names(kind: FamilyKind) -> tuple[str, ...]:
    """Sorted names of the families of one kind."""
    return tuple(sorted(name for name, family in FAMILIES.items() if family.kind == kind))
