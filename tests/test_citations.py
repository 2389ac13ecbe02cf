"""Every citation in the repository points at something a reader of the repository has.

Code and docs cite public sources (the report's equations and tables, the thesis, the NASA TM,
the standards) or the project's own files. This fails on a tracked text file that names a
document the repository does not contain, cites a section the cited docs file does not have,
or uses the tags and bare section numbers of documents outside the repository.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest


ROOT = Path(__file__).resolve().parents[1]
MODEL_DOCS = ("docs/model/reentry.md", "docs/model/boost.md", "docs/model/nesc-cases.md",
              "docs/model/planet.md",
              "docs/design.md")

_MD_PATH = re.compile(r"(?<![\w./-])((?:\.\./|\./)?[\w./-]*[\w-]\.md)\b")
_DOC_CITE = re.compile(
    r"(docs/(?:model/)?[\w-]+\.md)(?:'s)?,?\s+(?:sections?\s+|§\s*)?"
    r"(\d+(?:\.\d+)*(?:\([a-z]\d*\))?(?:\s*(?:-|–|,|and)\s*\d+(?:\.\d+)*(?:\([a-z]\d*\))?)*)")
_FOREIGN_TAG = re.compile(r"\[REC\]|\[OCR->\]|\[OCR→\]")
_GAP_ID = re.compile(r"(?<![\w.-])G(?:[1-9]|1\d|20)(?![\w.])")
_BARE_SECTION = re.compile(
    r"(?<![\w.§])(?<!Eq\. )(?<!Eqs\. )(?<!Table )(?<!Tables )(?<!Fig\. )(?<!App\. )"
    r"(?<!D\.)(1[0-4]\.\d\.\d{1,2})(?![\w.])")
# a public source named beside a section number ("NAVTRADEVCEN 801A section 7.6")
_PUBLIC_SOURCE = re.compile(r"NAVTRADEVCEN 801A|Martinsen|NASA/TM-2015-218675|TR8350\.2")
_SEC_WORD = re.compile(r"\b(?:Sec\.|[Ss]ections?)\s+(\d+(?:\.\d+)*)")


def tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split("\n")
        paths = [ROOT / p for p in out if p]
    except (OSError, subprocess.CalledProcessError):      # not a git checkout (an sdist)
        paths = [p for p in ROOT.rglob("*") if p.is_file() and ".git" not in p.parts]
    files = []
    for p in paths:
        try:
            p.read_bytes().decode("utf-8")
        except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
            continue                                        # binary (png, gz, msgpack)
        files.append(p)
    return files


def _tracked_paths() -> list[str]:
    global _PATHS
    if _PATHS is None:
        _PATHS = [p.relative_to(ROOT).as_posix() for p in tracked_text_files()]
    return _PATHS


_PATHS = None


def section_numbers(doc: Path) -> set[str]:
    """'1', '3.1', '13.4' from the headings; '13.4.12' from numbered items inside 13.4."""
    numbers: set[str] = set()
    current = None
    for line in doc.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", line)
        if m:
            current = m.group(1)
            numbers.add(current)
            continue
        m = re.match(r"(\d{1,2})\.\s", line)
        if m and current:
            numbers.add(f"{current}.{m.group(1)}")
    return numbers


def problems_in(path: Path, text: str) -> list[str]:
    rel = path.relative_to(ROOT).as_posix()
    found = []
    in_model_docs = rel in MODEL_DOCS
    lines = text.splitlines()
    # a file that names exactly one model doc may cite its sections as "section N"
    named = set(re.findall(r"docs/model/(reentry|boost|nesc-cases)\.md", text))
    default = named.pop() if len(named) == 1 else None
    for n, line in enumerate(lines, 1):
        near = (lines[n - 2] if n > 1 else "") + " " + line     # a citation may wrap
        where = f"{rel}:{n}"
        for m in _MD_PATH.finditer(line):
            name = m.group(1)
            if "://" in line[max(0, m.start() - 40):m.start()]:
                continue                                    # part of a URL
            if any(t == name or t.endswith("/" + name) for t in _tracked_paths()):
                continue                     # a file name or path tail, e.g. "validation/seed.md"
            if not ((ROOT / name).is_file() or (path.parent / name).is_file()):
                found.append(f"{where}: cites {name}, which the repository does not contain")
        for m in _DOC_CITE.finditer(line):
            doc = ROOT / m.group(1)
            if not doc.is_file():
                continue                                    # reported above
            have = section_numbers(doc)
            for num in re.findall(r"\d+(?:\.\d+)*", m.group(2)):
                if num not in have:
                    found.append(f"{where}: {m.group(1)} has no section {num}")
        if _FOREIGN_TAG.search(line):
            found.append(f"{where}: a tag of a document outside the repository: "
                         f"{_FOREIGN_TAG.search(line).group(0)}")
        if in_model_docs:
            continue                       # a model doc refers to its own sections freely
        if _GAP_ID.search(line) and "docs/model/boost.md" not in near and default != "boost":
            found.append(f"{where}: gap id {_GAP_ID.search(line).group(0)} without its document "
                         "(docs/model/boost.md 13)")
        if ".md" in near or "the report" in near or _PUBLIC_SOURCE.search(near):
            continue                       # the section belongs to the document named there
        bare = [m.group(1) for m in _BARE_SECTION.finditer(line)]
        bare += [m.group(1) for m in _SEC_WORD.finditer(line)]
        for num in bare:
            if default is None:
                found.append(f"{where}: section {num} of no named document (name it)")
            elif num not in section_numbers(ROOT / "docs" / "model" / f"{default}.md"):
                found.append(f"{where}: docs/model/{default}.md has no section {num}")
    return found


def test_model_docs_have_numbered_sections():
    for name in MODEL_DOCS:
        nums = section_numbers(ROOT / name)
        assert {"1", "2", "3"} <= nums, name


def test_the_checker_catches_each_kind_of_bad_citation():
    probe = ROOT / "sim_server" / "probe.py"             # never written: only its path is used
    bad = {
        "# see flight-notes.md 13.4.12": "does not contain",     # a document not in the repository
        "# the spec's [REC] choice": "tag",
        "# commands held over a step (G17)": "gap id",
        "# as 13.4.11 says": "no named document",
        "# as section 4 says": "no named document",
        "# docs/model/reentry.md 99.1": "no section 99.1",
        "# docs/model/boost.md 14.99": "no section 14.99",
    }
    for line, what in bad.items():
        got = problems_in(probe, line)
        assert got and what in got[0], (line, got)
    good = ["# docs/model/reentry.md 13.4.12 and docs/model/boost.md 12(d)",
            "# docs/model/boost.md sections 4-8, 14.1",
            "# (docs/model/boost.md 13, G17)",
            "# Eq. 3.55 of the report, Table 6.1, README.md",
            "# NAVTRADEVCEN 801A section 7.6 (the report's closing wish)",
            "# Martinsen 1968, section 4"]
    for line in good:
        assert problems_in(probe, line) == [], line


def test_no_file_cites_a_document_the_repository_does_not_contain():
    files = tracked_text_files()
    assert len(files) > 50
    found = []
    for p in files:
        if p == Path(__file__).resolve():
            continue                          # this file's probes are bad citations on purpose
        found += problems_in(p, p.read_text(encoding="utf-8"))
    assert not found, "\n".join(found[:60]) + (f"\n... {len(found)} in all" if found else "")


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "tests" / "sessions")
                                        .glob("*.msgpack")))
def test_golden_sessions_carry_no_foreign_citation(name):
    # a session's header holds the scenario text it was flown from, comments included
    data = (ROOT / "tests" / "sessions" / name).read_bytes()
    assert b"[REC]" not in data, name
    for m in re.finditer(rb"[\w./-]*[\w-]\.md\b", data):
        cited = m.group(0).decode("utf-8", "replace")
        assert any(t == cited or t.endswith("/" + cited) for t in _tracked_paths()), (name, cited)
