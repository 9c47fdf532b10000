#!/usr/bin/env python3
"""Every relative link of README.md, ARCHITECTURE.md and docs/*.md names a
file or folder of the checkout, and a `#fragment` a heading of that page
(issue 27: the front door's links are checked in CI).

    python3 scripts/doc-links.py
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchors(page: pathlib.Path) -> set[str]:
    """GitHub's anchors of the page's headings."""
    out = set()
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            title = re.sub(r"[^\w\- ]", "", title).replace(" ", "-")
            out.add(title)
    return out


def main() -> int:
    pages = [ROOT / "README.md", ROOT / "ARCHITECTURE.md", *sorted((ROOT / "docs").rglob("*.md"))]
    pages += sorted(ROOT.glob("crates/*/README.md"))
    bad = 0
    for page in pages:
        inside = False
        for i, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            if line.startswith("```"):
                inside = not inside
            if inside:
                continue
            for target in LINK.findall(line):
                if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                    continue
                path, _, fragment = target.partition("#")
                dest = (page.parent / path).resolve()
                rel = page.relative_to(ROOT)
                if not dest.exists():
                    print(f"{rel}:{i}: link to a missing file: {target}")
                    bad += 1
                elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
                    print(f"{rel}:{i}: link to a missing heading: {target}")
                    bad += 1
    if bad:
        return 1
    print(f"every relative link of {len(pages)} pages resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
