#!/usr/bin/env python3
"""Every Markdown file the repository cites exists inside the repository.

Scans code, scripts, tests, configs and docs for names ending in ".md" (bare or relative) and
resolves each one: against the citing file's folder, then against the repository root, then (a
bare name only) anywhere in the repository. URLs are not citations of our files and are
skipped. A citation that resolves outside the repository, or nowhere, fails; so does a "§N.M"
after it that is not a numbered heading of that file.

    tests/docs/cited_docs_test.py REPO_ROOT
"""
import functools
import pathlib
import re
import sys

SCANNED_SUFFIXES = {".cpp", ".hpp", ".h", ".py", ".sh", ".md", ".txt", ".cmake", ".json", ""}
SKIPPED_DIRS = {".git", "build", "build-san", "demo", "__pycache__", "corpus"}
CITATION = re.compile(r"(?<![\w/.:-])((?:\.{1,2}/|[\w-]+/)*[\w.-]+\.md)\b(?:`?\s*§(\d+(?:\.\d+)*))?")
HEADING = re.compile(r"^#+\s+(\d+(?:\.\d+)*)\.?\s", re.MULTILINE)
URL = re.compile(r"\b[a-z]+://\S+")
# Files the tools write, named in their docs and help (eval-table's table.md), not citations.
OUTPUT_NAMES = {"table.md"}


def scanned_files(root):
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root)
        if any(part in SKIPPED_DIRS or part.startswith("build") for part in rel.parts[:-1]):
            continue
        if path.is_file() and (path.suffix in SCANNED_SUFFIXES or path.name == "CMakeLists.txt"):
            yield path


def resolve(root, citing, cited, names):
    """The cited file inside the repository, or None."""
    for base in (citing.parent, root):
        target = (base / cited).resolve()
        if target.is_file():
            return target if target.is_relative_to(root) else None
    return names.get(cited) if "/" not in cited else None


@functools.lru_cache(maxsize=None)
def sections(path):
    return set(HEADING.findall(path.read_text(encoding="utf-8")))


def main():
    root = pathlib.Path(sys.argv[1]).resolve()
    names = {p.name: p for p in root.rglob("*.md") if ".git" not in p.parts}
    missing, cited_count = [], 0
    for path in scanned_files(root):
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            for cited, section in CITATION.findall(URL.sub("", line)):
                if pathlib.PurePath(cited).name in OUTPUT_NAMES:
                    continue
                cited_count += 1
                where = f"{path.relative_to(root)}:{number}: {cited}"
                target = resolve(root, path, cited, names)
                if target is None:
                    missing.append(where)
                elif section and section not in sections(target):
                    missing.append(f"{where} §{section} (no such numbered heading)")
    if cited_count < 100:  # the scan itself broke (the repository cites hundreds)
        sys.exit(f"FAIL: only {cited_count} citations of .md files found")
    if missing:
        print("FAIL: cited Markdown files that are not in the repository:", *missing, sep="\n  ")
        sys.exit(1)
    print(f"PASS: {cited_count} citations of .md files, every one inside the repository")


if __name__ == "__main__":
    main()
