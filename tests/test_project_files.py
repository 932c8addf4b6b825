"""The files a lab checks before adopting the tool: license, third-party terms, citation, typing."""

from __future__ import annotations

import re
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_license_matches_pyproject_and_third_party_terms_are_listed() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "Apache-2.0"}
    assert (
        "Apache License" in (ROOT / "LICENSE").read_text() and "Version 2.0" in (ROOT / "LICENSE").read_text()
    )
    notes = (ROOT / "THIRD_PARTY.md").read_text()
    for term in ("BSD-3-Clause", "BSD-2-Clause", "CC BY 4.0", "Dex-Net"):
        assert term in notes


def test_citation_names_the_tool_the_paper_and_the_datasets() -> None:
    text = (ROOT / "CITATION.cff").read_text()
    assert text.startswith("cff-version: 1.2.0")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert re.search(rf"^version: {re.escape(project['version'])}$", text, re.M)
    for title in ("Generalizing 6-DoF Grasp Detection via Domain Prior Knowledge", "Yale-CMU-Berkeley",
                  "Dex-Net 2.0", "GraspNet-1Billion"):  # fmt: skip
        assert title in text


def test_both_packages_say_they_are_typed() -> None:
    assert (ROOT / "harness" / "py.typed").is_file() and (ROOT / "policies" / "py.typed").is_file()


def test_the_changelog_has_the_packages_version() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert f"## {project['version']}" in (ROOT / "CHANGELOG.md").read_text()
