#!/usr/bin/env python3
"""No README line over 120 characters outside tables, code and comments
(issue 27, item 20): prose a reader does not have to scroll sideways.

    python3 scripts/readme-lines.py [FILE ...]   (default: README.md, docs/*.md)
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def long_lines(path: pathlib.Path) -> list[tuple[int, int]]:
    inside, bad = False, []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("```"):
            inside = not inside
            continue
        if inside or line.startswith("|") or line.startswith("<!--"):
            continue
        if len(line) > 120:
            bad.append((i, len(line)))
    return bad


def main() -> int:
    files = [pathlib.Path(a) for a in sys.argv[1:]] or [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    bad = 0
    for f in files:
        for i, n in long_lines(f):
            print(f"{f.relative_to(ROOT) if f.is_absolute() else f}:{i}: {n} characters (at most 120 outside tables and code)")
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
