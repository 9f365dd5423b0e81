"""Text a user reads cites docs/math.md (shipped with the project), never MATH.md (a file users do not
have), and every cited section number is a numbered section of docs/math.md."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MATH = ROOT / "docs" / "math.md"

#: the numeric core, whose owner updates its citations (listed for them; remove a prefix once done)
BEING_REPLACED: tuple[str, ...] = ()

#: a citation: "math.md §4", "[math.md](math.md) §2–5", "docs/math.md §4-5", "§2, §4, §5" after one
CITATION = re.compile(r"math\.md\)?\s*((?:§\s*\d+(?:\s*[–-]\s*\d+)?(?:,\s*)?)+)")


def _texts() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "specs").glob("*"))]
    for folder in ("hybridroute", "tests", "bench"):
        files += sorted((ROOT / folder).rglob("*.py"))
    return [f for f in files if f.is_file() and not f.relative_to(ROOT).as_posix().startswith(BEING_REPLACED)]


def _sections() -> set[int]:
    return {int(m.group(1)) for m in re.finditer(r"^## (\d+)\. ", MATH.read_text(encoding="utf-8"), re.M)}


def _cited(text: str) -> set[int]:
    out: set[int] = set()
    for m in CITATION.finditer(text):
        for part in re.finditer(r"(\d+)(?:\s*[–-]\s*(\d+))?", m.group(1)):
            lo = int(part.group(1))
            hi = int(part.group(2) or lo)
            out.update(range(lo, hi + 1))
    return out


def test_the_citation_pattern_reads_ranges_and_lists() -> None:
    assert _cited("(docs/math.md §2–5)") == {2, 3, 4, 5}
    assert _cited("(docs/math.md §2, §4, §5)") == {2, 4, 5}
    assert _cited("[math.md](math.md) §3 and") == {3}


def test_no_file_points_at_MATH_md() -> None:
    this = Path(__file__).resolve()
    offending = [f.relative_to(ROOT).as_posix() for f in _texts() if f != this and "MATH.md" in f.read_text(encoding="utf-8")]
    assert offending == []


def test_every_cited_section_exists() -> None:
    sections = _sections()
    assert sections, "docs/math.md has no numbered sections"
    assert sorted(sections) == list(range(1, max(sections) + 1))  # numbered 1, 2, ... without gaps
    missing = {f.relative_to(ROOT).as_posix(): sorted(_cited(f.read_text(encoding="utf-8")) - sections)
               for f in _texts()}
    assert {k: v for k, v in missing.items() if v} == {}
