"""Issue 16: per-test, per-controller medians over seeds of experiment runs
(MuJoCo or the CLI's) from DIR/{tracking,line-reset}/seeds.csv: the tables of
docs/mujoco.md.

    python3 scripts/mujoco/table.py runs/mj20 runs/cli20
    python3 scripts/mujoco/table.py --pair runs/mj-slip-paper runs/mj-slip-robust
"""
import csv, sys, os, math, statistics as st


def _stats(d, test):
    """{controller: (median steady, median peak, worst peak, median cost, lost, diverged)}"""
    f = os.path.join(d, test, "seeds.csv")
    rows = list(csv.DictReader(open(f)))
    K = {"steady": ("steady err [m, rad]", "steady_state_error"), "peak": ("peak err [m, rad]", "peak_error"),
         "cost": ("cost [m², rad²]", "cost")}
    val = lambda r, k: float(r[K[k][0]] if K[k][0] in r else r[K[k][1]])  # noqa: E731
    out = {}
    for c in dict.fromkeys(r["controller"] for r in rows):
        m = [r for r in rows if r["controller"] == c]
        div = [r["diverged"] in ("true", "True", "1") for r in m]
        ss = [val(r, "steady") for r in m]
        pk = [val(r, "peak") for r in m]
        lost = sum(1 for dv, s in zip(div, ss) if dv or not s <= 0.01)
        out[c] = (st.median(ss), st.median(pk), max(pk), st.median([val(r, "cost") for r in m]), lost, sum(div), len(m))
    return out


def pair(a, b):
    """Two runs (safety = paper, robust) of the eight controllers side by side."""
    print(f"\n{a} | {b}")
    print("| controller | tracking steady err | tracking cost | tracking lost | line peak err after reset | line worst peak | line lost | diverged |")
    print("|---|---|---|---|---|---|---|---|")
    ta, tb, la, lb = _stats(a, "tracking"), _stats(b, "tracking"), _stats(a, "line-reset"), _stats(b, "line-reset")
    for c in ta:
        print(f"| {c} | {ta[c][0]:.2e} / {tb[c][0]:.2e} | {ta[c][3]:.1f} / {tb[c][3]:.1f} | {ta[c][4]} / {tb[c][4]} "
              f"| {la[c][1]:.2e} / {lb[c][1]:.2e} | {la[c][2]:.2e} / {lb[c][2]:.2e} | {la[c][4]} / {lb[c][4]} "
              f"| {ta[c][5] + la[c][5]} / {tb[c][5] + lb[c][5]} |")


def main(argv):
    if argv[:1] == ["--pair"]:
        pair(argv[1], argv[2])
        return
    for d in argv:
        for test in ("tracking", "line-reset"):
            f = os.path.join(d, test, "seeds.csv")
            if not os.path.exists(f):
                continue
            rows = list(csv.DictReader(open(f)))
            ctrls = list(dict.fromkeys(r["controller"] for r in rows))
            print(f"\n{d} {test} ({len(set(r['seed'] for r in rows))} seeds)")
            print("| controller | median steady err | median peak err | worst peak err | median cost | lost | diverged |")
            print("|---|---|---|---|---|---|---|")
            for c in ctrls:
                m = [r for r in rows if r["controller"] == c]
                K = {"steady err [m, rad]": "steady_state_error", "peak err [m, rad]": "peak_error", "cost [m², rad²]": "cost"}
                fl = lambda k: [float(r.get(k, r.get(K[k]))) if r.get(k, r.get(K[k])) not in ("", "inf") else math.inf for r in m]
                div = sum(1 for r in m if r["diverged"] in ("true", "True", "1"))
                ss = fl("steady err [m, rad]"); pk = fl("peak err [m, rad]"); co = fl("cost [m², rad²]")
                lost = sum(1 for r, s in zip(m, ss) if r["diverged"] in ("true", "True", "1") or not s <= 0.01)
                print(f"| {c} | {st.median(ss):.3e} | {st.median(pk):.3e} | {max(pk):.3e} | {st.median(co):.4g} | {lost} | {div} |")


if __name__ == "__main__":
    main(sys.argv[1:])
