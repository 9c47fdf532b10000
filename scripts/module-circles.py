#!/usr/bin/env python3
"""No import circle between the modules of a crate (issue 26).

For every crate under crates/, each top-level module of src/ (a file
`foo.rs` or a folder `foo/`) is a node, and `crate::foo` written in its
code (comments and `#[cfg(test)]` modules left out) is an arrow to `foo`.
Prints each crate's circles (strongly connected components of more than
one module) and exits 1 if there is any, 0 otherwise.

    python3 scripts/module-circles.py
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
REF = re.compile(r"\bcrate::([a-z_][a-z0-9_]*)")


def code_of(text: str) -> str:
    """The text without comments and without `#[cfg(test)]` items."""
    text = re.split(r"^\s*#\[cfg\(test\)\]", text, flags=re.M)[0]
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def module_of(src: pathlib.Path, f: pathlib.Path) -> str:
    rel = f.relative_to(src)
    name = rel.parts[0]
    return name[:-3] if name.endswith(".rs") else name


def circles(src: pathlib.Path) -> list[list[str]]:
    graph: dict[str, set[str]] = {}
    for f in sorted(src.rglob("*.rs")):
        m = module_of(src, f)
        if m in ("lib", "main"):
            continue
        graph.setdefault(m, set())
        for target in REF.findall(code_of(f.read_text(encoding="utf-8"))):
            if target != m:
                graph[m].add(target)
    nodes = set(graph)
    for m in graph:
        graph[m] &= nodes
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    bad = 0
    for src in sorted(ROOT.glob("crates/*/src")):
        for c in circles(src):
            bad += 1
            print(f"{src.parent.name}: import circle: {' -> '.join(c)}")
    if bad:
        return 1
    print("no import circle between the modules of any crate")
    return 0


if __name__ == "__main__":
    sys.exit(main())
