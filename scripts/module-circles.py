#!/usr/bin/env python3
"""No import circle between the modules of a crate (issue 26).

For every crate under crates/, each module of src/ (a file `foo.rs`, or a
folder's `foo/mod.rs`, at any depth) is a node, and a path to another
module written in its code (`crate::a::b`, `super::x`, `self::x`, and the
items of a `use super::{x, y}` group; comments and `#[cfg(test)]` items
left out) is an arrow to the deepest module that path names. A module and
the modules inside it are one room seen from two sides (a folder's
`mod.rs` declares and re-exports its children, which use what it
defines), so arrows between a module and its own descendants are not
counted; every other pair is: siblings, cousins, and top-level modules.
Prints each crate's circles (strongly connected components of more than
one module) and exits 1 if there is any, 0 otherwise.

    python3 scripts/module-circles.py
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
IDENT = r"[a-z_][a-z0-9_]*"
REF = re.compile(r"\b(crate|super|self)((?:::" + IDENT + r")+)")
GROUP = re.compile(r"\b(crate|super|self)((?:::" + IDENT + r")*)::\{([^{}]*)\}")


def code_of(text: str) -> str:
    """The text without comments and without `#[cfg(test)]` items."""
    text = re.split(r"^\s*#\[cfg\(test\)\]", text, flags=re.M)[0]
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def module_path(src: pathlib.Path, f: pathlib.Path) -> tuple[str, ...]:
    """`a/b.rs` and `a/b/mod.rs` are module `(a, b)`; `lib.rs` is `()`."""
    parts = list(f.relative_to(src).parts)
    last = parts.pop()
    if last not in ("mod.rs", "lib.rs", "main.rs"):
        parts.append(last[:-3])
    return tuple(parts)


def targets(me: tuple[str, ...], code: str, modules: set) -> set:
    """The modules `code` of module `me` names."""
    out = set()

    def resolve(base: str, rest: list[str]) -> None:
        if base == "crate":
            start: tuple[str, ...] = ()
        elif base == "super":
            start = me[:-1]
        else:
            start = me
        path = list(start)
        while rest and rest[0] == "super":
            rest.pop(0)
            path = path[:-1]
        best = None
        for name in rest:
            path.append(name)
            if tuple(path) in modules:
                best = tuple(path)
            else:
                break
        if best is None and base == "super" and tuple(start) in modules:
            best = tuple(start)
        if best is not None:
            out.add(best)

    for m in REF.finditer(code):
        resolve(m.group(1), [p for p in m.group(2).split("::") if p])
    for m in GROUP.finditer(code):
        prefix = [p for p in m.group(2).split("::") if p]
        for item in m.group(3).split(","):
            first = item.strip().split("::")[0].strip()
            if re.fullmatch(IDENT, first or "-"):
                resolve(m.group(1), prefix + [first])
    return out


def nested(a: tuple, b: tuple) -> bool:
    """Whether one of `a`, `b` is inside the other (or they are one)."""
    n = min(len(a), len(b))
    return a[:n] == b[:n]


def circles(src: pathlib.Path) -> list[list[str]]:
    files = sorted(src.rglob("*.rs"))
    modules = {module_path(src, f) for f in files}
    graph: dict[tuple, set] = {}
    for f in files:
        me = module_path(src, f)
        if me == ():
            continue
        code = code_of(f.read_text(encoding="utf-8"))
        graph.setdefault(me, set())
        for t in targets(me, code, modules):
            if t != () and not nested(me, t):
                graph[me].add(t)
    for m in list(graph):
        for t in graph[m]:
            graph.setdefault(t, set())
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v) -> None:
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
                out.append(sorted("::".join(c) for c in comp))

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
