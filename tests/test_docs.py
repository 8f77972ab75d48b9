"""The docs name only files that exist: every repository path in the README, the docs and the model notes (the
changelog, which is history, may name what has gone)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOCS = [ROOT / "README.md", ROOT / "models" / "README.md", ROOT / "renders" / "README.md",
        ROOT / "firmware" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PATH = re.compile(r"(?<![\w/.-])((?:docs|models|inchworm_mj|benchmarks|tests|firmware|renders|\.ci)/[\w./-]*\w)")


def named_paths(text: str) -> set[str]:
    """Repository paths a text names (``docs/friction.md``, ``inchworm_mj/sma/limits.py``, ``models/``)."""
    return {m.group(1) for m in PATH.finditer(text)}


def test_the_path_finder_finds_paths() -> None:
    assert named_paths("see docs/friction.md, `inchworm_mj/sma/limits.py` and DIR/summary.json") == {
        "docs/friction.md", "inchworm_mj/sma/limits.py"}


@pytest.mark.parametrize("doc", [d for d in DOCS if d.exists()], ids=lambda d: str(d.relative_to(ROOT)))
def test_every_path_a_doc_names_exists(doc: Path) -> None:
    text = doc.read_text(encoding="utf-8")
    missing = sorted(p for p in named_paths(text) if not (ROOT / p).exists() and not any(ROOT.glob(p)))
    assert not missing, f"{doc.relative_to(ROOT)} names files that are not in the repository: {missing}"
