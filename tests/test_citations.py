"""Every citation of a rule points into the repository: the file exists and so does the section.

Code and docs cite the rules as ``docs/reference/<file>.md §N.M`` (and the user guides as
``docs/<file>.md``). This test reads every Python and Markdown file of the repository and fails
on a cited file that does not exist, a cited section that has no heading in that file, or a
citation of the specification files the project was first written from, which are not part of it.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "docs" / "reference"
SOURCES = [
    p
    for folder in ("depp_envs", "baselines", "matrix_games", "tests", "benchmarks", "scripts", "examples", "docs")
    for p in (ROOT / folder).rglob("*")
    if p.suffix in (".py", ".md") and "__pycache__" not in p.parts
] + [ROOT / "README.md"]

#: "docs/reference/battle.md §7.9", "docs/reference/algorithms.md §4.3" (inside docs/reference), with "§6 P8"-style labels after
CITATION = re.compile(r"(?P<path>(?:docs/reference/)?(?P<name>[a-z_]+)\.md)\s*§\s*(?P<section>\d+(?:\.\d+)*)")
DOC_PATH = re.compile(r"\bdocs/(?P<rest>[\w./-]+\.md)")
HEADING = re.compile(r"^#{1,6}\s+(?P<number>\d+(?:\.\d+)*)\.?\s", flags=re.M)
#: the project's first specifications, outside the repository: never cited
FORBIDDEN = re.compile(r"\b(?:DESIGN\.md|shared/specs/|specs/(?:battle|discrete_pp|continuous_pp|algorithms|interfaces)\.md)")


def _sections(path: Path) -> set[str]:
    return {m.group("number") for m in HEADING.finditer(path.read_text())}


SECTIONS = {p.stem: _sections(p) for p in REFERENCE.glob("*.md")}


def _citations():
    for source in SOURCES:
        if source == Path(__file__).resolve():
            continue  # its own examples
        text = source.read_text(errors="replace")
        for match in CITATION.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            yield source.relative_to(ROOT), line, match


def test_the_reference_files_exist():
    assert {"battle", "discrete_pp", "continuous_pp", "matrix_games", "algorithms", "interfaces"} <= set(SECTIONS)
    assert all(len(sections) >= 5 for sections in SECTIONS.values())


def test_every_cited_section_exists():
    missing = []
    for source, line, match in _citations():
        name, section, path = match.group("name"), match.group("section"), match.group("path")
        bare = not path.startswith("docs/reference/")
        if bare and not str(source).startswith("docs/reference"):
            missing.append(f"{source}:{line}: {match.group(0)!r} (write docs/reference/{name}.md)")
        elif name not in SECTIONS:
            missing.append(f"{source}:{line}: {match.group(0)!r}: no docs/reference/{name}.md")
        elif section not in SECTIONS[name]:
            missing.append(f"{source}:{line}: {match.group(0)!r}: docs/reference/{name}.md has no section {section}")
    assert not missing, "\n".join(missing)


def test_every_cited_doc_exists():
    missing = []
    for source in SOURCES:
        text = source.read_text(errors="replace")
        for match in DOC_PATH.finditer(text):
            target = ROOT / "docs" / match.group("rest")
            if not target.exists():
                missing.append(f"{source.relative_to(ROOT)}: docs/{match.group('rest')}")
    assert not missing, "\n".join(missing)


def test_no_citation_of_the_first_specifications():
    hits = []
    for source in SOURCES:
        if source == Path(__file__).resolve():
            continue  # the pattern itself
        text = source.read_text(errors="replace")
        hits += [f"{source.relative_to(ROOT)}: {m.group(0)}" for m in FORBIDDEN.finditer(text)]
    assert not hits, "cite docs/reference/ instead:\n" + "\n".join(hits)


def test_the_citation_pattern_finds_what_it_should():
    found = [m.group("path", "section") for m in CITATION.finditer("see docs/reference/battle.md §7.9 and algorithms.md § 4.3")]
    assert found == [("docs/reference/battle.md", "7.9"), ("algorithms.md", "4.3")]
    assert _sections(REFERENCE / "battle.md") >= {"2.1", "7.9", "8.2"}
