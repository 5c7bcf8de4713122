"""The files an open-source project needs (issue 28), and one version everywhere."""

from __future__ import annotations

import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

import gaitmodes

ROOT = Path(__file__).resolve().parents[1]


def cargo_version() -> str:
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    return cargo["workspace"]["package"]["version"]


def test_the_version_is_written_once_and_read_everywhere():
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in py and py["dynamic"] == ["version"]  # from Cargo.toml
    assert gaitmodes.__version__ == cargo_version()
    from importlib.metadata import version

    assert version("gaitmodes") == cargo_version()


def test_the_licence_is_mit_and_the_metadata_says_so():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "Permission is hereby granted" in text
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert py["license"] == "MIT" and py["license-files"] == ["LICENSE"]
    assert {"keywords", "classifiers", "authors"} <= set(py)
    assert "Typing :: Typed" in py["classifiers"]


def test_the_citation_file_cites_the_software_and_the_paper():
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == cargo_version() and cff["license"] == "MIT"
    paper = cff["references"][0]
    assert paper["title"].startswith("Interlimb neural connection is not required")
    assert [a["family-names"] for a in paper["authors"]] == [
        "Tero",
        "Akiyama",
        "Owaki",
        "Kano",
        "Ishiguro",
        "Kobayashi",
    ]


def test_the_changelog_is_in_keep_a_changelog_form():
    text = (ROOT / "CHANGELOG.md").read_text()
    versions = re.findall(r"^## \[([^\]]+)\](?: - (\d{4}-\d{2}-\d{2}))?$", text, re.M)
    assert versions[0] == ("Unreleased", "")
    released = [v for v, _ in versions[1:]]
    assert released and released[0] == cargo_version()  # the latest release is this version
    assert all(d for _, d in versions[1:])
    kinds = set(re.findall(r"^### (.+)$", text, re.M))
    assert kinds <= {"Added", "Changed", "Deprecated", "Removed", "Fixed", "Security"}, kinds
    assert "keepachangelog.com" in text


def test_contributing_says_how_to_set_up_test_and_check_the_tests():
    text = (ROOT / "CONTRIBUTING.md").read_text()
    for needed in (
        "make test",
        "pip install -e",
        "tools/planted.py",
        "make mutants",
        "docs/style.md",
    ):
        assert needed in text, needed
    assert (ROOT / "docs" / "style.md").exists()
