"""The documentation as a newcomer reads it: every relative link of README.md, CHANGELOG.md,
examples/ and doc/ (decision records included) points at a file that exists, every file or
folder of the repository the text names in backticks exists, and the README stays a front door
(at most 150 lines)."""

from __future__ import annotations

import re

import pytest

from support import REPO

PAGES = sorted([REPO / "README.md", REPO / "CHANGELOG.md", REPO / "examples" / "README.md",
                *(REPO / "doc").rglob("*.md")])
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
#: a path the text names: a top-level folder of the repository, then more of it
NAMED = re.compile(r"`((?:afc_ros|config|doc|test|examples|benchmarks|launch)/[\w./*-]*\w)`")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_link_and_named_path_exists(page):
    text = page.read_text()
    missing = [target for target in LINK.findall(text)
               if "://" not in target and not target.startswith("mailto:")
               and not (page.parent / target).exists()]
    missing += [path for path in NAMED.findall(text) if not any(c in path for c in "*<") and "NNNN" not in path
                and not (REPO / path).exists()]
    assert not missing, f"{page.relative_to(REPO)} names what does not exist: {missing}"


def test_the_readme_is_a_front_door():
    assert len((REPO / "README.md").read_text().splitlines()) <= 150
