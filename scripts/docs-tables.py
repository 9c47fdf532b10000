"""The generated blocks of README.md and docs/*.md, filled from the runs of
scripts/docs.sh (which gives this script their folder).

A page marks a block with

    <!-- generated: NAME (bash scripts/docs.sh) -->
    ...
    <!-- end generated -->

and NAME picks its source below. Every number in such a block is read from
a file the run wrote. The prose around the blocks of docs/results.md and
docs/reliability.md states no number the runs give; where it states a
finding in words ("only the speed at the start moves the ordering"),
`check_findings` tests it against the same files, so that a change in the
code that makes a sentence false fails `docs.sh --check` with the sentence
quoted.

    python3 scripts/docs-tables.py RUNS 0|1     (1: check only, exit 1 if stale)
"""

import csv
import glob
import json
import math
import os
import re
import statistics
import sys
import textwrap

tmp, check = sys.argv[1], sys.argv[2] == "1"

ADAPTIVE = ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA"]
UT_VS_EKF = [("UT-HCE", "EKF-HCE"), ("UT-CAU", "EKF-CAU"), ("UT-DUA", "EKF-DUA")]
# The calibrated reading's folders: examples/studies/readings.toml on two
# master seeds; its point 0 is the defaults, point 1 the calibrated reading.
READING_SEEDS = (0, 1)


def path(name):
    return os.path.join(tmp, name)


def rows(name):
    with open(path(name), encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def load(name):
    with open(path(name), encoding="utf-8") as f:
        return json.load(f)


def text(name):
    with open(path(name), encoding="utf-8") as f:
        return f.read()


def table(body, head):
    a = body.index(head)
    b = body.find("\n\n", a)
    return body[a : b if b >= 0 else len(body)].rstrip("\n")


def wrap(paragraph):
    return "\n".join(textwrap.wrap(paragraph, 78, break_long_words=False, break_on_hyphens=False))


def sci(v):
    """`v` in three significant digits, the exponent as the reports write it (1.00e-4)."""
    return re.sub(r"e([+-])0*(\d)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), f"{v:.2e}")


def span(values, fmt="{:.2g}"):
    """`a-b` (or `a` when they are equal as printed) over `values`."""
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return lo if lo == hi else f"{lo}-{hi}"


# ---------------------------------------------------------------- Table II


def table_ii(folder):
    return table(text(f"{folder}/report.md"), "| Controller | Median")


def paper_table(folder):
    """The paper's Table II as the run's report gives it, in brackets:
    {controller: {"median": .., "rank": ..}}."""
    out = {}
    for line in table_ii(folder).splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        paper = [re.search(r"\(([^)]*)\)", c).group(1) for c in cells[1:6]]
        out[cells[0]] = {
            "median": float(paper[0]),
            "rank": None if paper[4] == "-" else int(paper[4]),
        }
    return out


def tests_text(folder):
    """The prose beside Table II: its omnibus tests and the Games-Howell
    pairs that are not significant, every number from stats.json."""
    d = load(f"{folder}/stats.json")
    g = lambda v: f"{v:.4g}"
    lv, we, bf, kw = d["levene"], d["welch"], d["brown_forsythe"], d["kruskal_wallis"]
    worst = max(t["p"] for t in (lv, we, bf, kw))
    exp = int(math.floor(math.log10(worst))) + 1
    pairs = d["games_howell"]
    not_sig = [p for p in pairs if p["p"] >= 0.05]
    body = (
        "Tests on the six adaptive controllers (Levene, Welch, Brown-Forsythe and "
        "Games-Howell on `ln C`, Kruskal-Wallis on `C`): "
        f"Levene F({g(lv['df1'])}, {g(lv['df2'])}) = {g(lv['statistic'])}, "
        f"Welch F({g(we['df1'])}, {g(we['df2'])}) = {g(we['statistic'])}, "
        f"Brown-Forsythe F*({g(bf['df1'])}, {g(bf['df2'])}) = {g(bf['statistic'])}, "
        f"Kruskal-Wallis H({g(kw['df'])}) = {g(kw['statistic'])}, all p < 1e{exp}: "
        "equal variances rejected, equal means rejected. Games-Howell: "
        f"{len(pairs) - len(not_sig)} of the {len(pairs)} pairs differ at the 5 % level"
    )
    if not_sig:
        body += "; not " + ", ".join(f"{p['a']} vs {p['b']} (p = {p['p']:.3g})" for p in not_sig)
    return wrap(body + ".")


def controllers(folder):
    return {c["name"]: c for c in load(f"{folder}/stats.json")["controllers"]}


def claims(folder):
    return {c["claim"]: c for c in load(f"{folder}/stats.json")["claims"]}


# ------------------------------------------------------------- the studies


def study_points(folder):
    """{point: {"levels": {factor: level}, "pairs": {(a, b): row}, "claims": {claim: row}}}."""
    pairs = rows(f"{folder}/pairs.csv")
    factors = list(pairs[0].keys())
    factors = factors[factors.index("point") + 1 : factors.index("first")]
    points = {}
    for r in pairs:
        p = points.setdefault(int(r["point"]), {"levels": {k: r[k] for k in factors}, "pairs": {}, "claims": {}})
        p["pairs"][(r["first"], r["second"])] = r
    for r in rows(f"{folder}/claims.csv"):
        points[int(r["point"])]["claims"][r["claim"]] = r
    return points


def wins(r):
    return int(r["wins_first"]), int(r["n"])


def majority(r):
    """The first wins more than half of the untied trials, sign test p < 0.05."""
    w, n = wins(r)
    return 2 * w > n and float(r["p_sign"]) < 0.05


def pair_cell(r):
    w, n = wins(r)
    return f"{w}/{n}, {float(r['median_ratio']):.2f}"


def holding(p):
    return sum(c["verdict"] == "holds" for c in p["claims"].values())


def level_text(factor, level):
    keys = factor.split("+")
    if len(keys) == 1:
        return f"`{factor} = {level}`"
    values = json.loads(level)
    short = [keys[0]] + [k.split(".", 1)[1] for k in keys[1:]]
    return f"`{', '.join(short)} = {', '.join(str(v) for v in values)}`"


def oat_changed(points, i):
    base = points[0]["levels"]
    return [f for f, v in points[i]["levels"].items() if v != base[f]]


def oat_table():
    points = study_points("calibration-oat")
    out = [
        "| point | UT-HCE vs EKF-HCE | UT-CAU vs EKF-CAU | UT-DUA vs EKF-DUA | claims holding |",
        "|---|---|---|---|---|",
    ]
    for i, p in sorted(points.items()):
        changed = oat_changed(points, i)
        label = "defaults" if not changed else ", ".join(level_text(f, p["levels"][f]) for f in changed)
        cells = [pair_cell(p["pairs"][pair]) for pair in UT_VS_EKF]
        out.append(f"| {label} | {' | '.join(cells)} | {holding(p)} of {len(p['claims'])} |")
    return "\n".join(out)


def full_table():
    points = study_points("calibration-full")
    out = [
        "| `trajectory.v0` | robot at t = 0 | duration | UT-HCE vs EKF-HCE | UT-CAU vs EKF-CAU | UT-DUA vs EKF-DUA |",
        "|---|---|---|---|---|---|",
    ]
    for _, p in sorted(points.items()):
        lv = p["levels"]
        cells = [pair_cell(p["pairs"][pair]) for pair in UT_VS_EKF]
        out.append(
            f"| {float(lv['trajectory.v0']):g} m/s | {lv['simulation.initial_speed']} "
            f"| {float(lv['trajectory.duration']):g} s | {' | '.join(cells)} |"
        )
    winners = [p["levels"] for _, p in sorted(points.items()) if all(majority(p["pairs"][x]) for x in UT_VS_EKF)]
    said = "; ".join(
        f"`v0 = {float(w['trajectory.v0']):g}`, {w['simulation.initial_speed']}, "
        f"{float(w['trajectory.duration']):g} s"
        for w in winners
    )
    out += [
        "",
        wrap(
            f"UT beats EKF in all three modes (more than half of the untied paired trials, "
            f"sign test p < 0.05) at {len(winners)} of the {len(points)} points: {said}."
        ),
    ]
    return "\n".join(out)


def readings():
    """{seed: (defaults point, calibrated point)} of examples/studies/readings.toml."""
    out = {}
    for s in READING_SEEDS:
        pts = study_points(f"readings-{s}")
        out[s] = (pts[0], pts[1])
    return out


def claim_cell(p, claim):
    c = p["claims"][claim]
    if c["verdict"] == "holds":
        cell = "**yes**"
    else:
        d = c["detail"]
        if " beats " in claim:
            why = "EKF significantly lower" if "higher" in d and "; significant" in d else "n.s."
        elif " of 15 pairs" in d:
            why = d.split(" pairs")[0]
        else:
            why = "; ".join(
                part.split(":")[0] + (" n.s." if "(n.s.)" in part else " reversed")
                for part in d.split("; ")
                if "lower (significant)" not in part
            )
        cell = f"no ({why})"
    for a, b in UT_VS_EKF:
        if claim == f"{a} beats {b}":
            cell += f" {pair_cell(p['pairs'][(a, b)])}"
    return cell


def readings_claims():
    rd = readings()
    cols = [(f"defaults, seed {s}", rd[s][0]) for s in READING_SEEDS] + [
        (f"calibrated, seed {s}", rd[s][1]) for s in READING_SEEDS
    ]
    names = list(rd[READING_SEEDS[0]][0]["claims"])
    out = [
        "| claim (Remark IV.1) | " + " | ".join(c for c, _ in cols) + " |",
        "|---" * (len(cols) + 1) + "|",
    ]
    for n in names:
        out.append(f"| {n} | " + " | ".join(claim_cell(p, n) for _, p in cols) + " |")
    return "\n".join(out)


def readings_findings():
    rd = readings()
    first = READING_SEEDS[0]
    folder = f"readings-{first}/points/001"
    paper = paper_table(folder)
    ours = controllers(folder)
    held_cal = " and ".join(str(holding(rd[s][1])) for s in READING_SEEDS)
    held_def = " and ".join(str(holding(rd[s][0])) for s in READING_SEEDS)
    n_claims = len(rd[first][1]["claims"])
    seeds = " and ".join(str(s) for s in READING_SEEDS)
    ratio = " and ".join(f"{float(rd[s][1]['pairs'][('UT-DUA', 'EKF-DUA')]['median_ratio']):.2f}" for s in READING_SEEDS)
    paper_ratio = paper["UT-DUA"]["median"] / paper["EKF-DUA"]["median"]
    scale = {k: ours[k]["median"] / paper[k]["median"] for k in paper}
    groups = {
        "dual and cautious": [k for k in ADAPTIVE if k.endswith(("DUA", "CAU"))],
        "HCE": [k for k in ADAPTIVE if k.endswith("HCE")],
    }
    swapped = [k for k in ADAPTIVE if ours[k]["rank"] != paper[k]["rank"]]
    div = {s: controllers(f"readings-{s}/points/001") for s in READING_SEEDS}
    trials = ours["UT-DUA"]["n"]
    hce = [div[s][k]["n_diverged"] for s in READING_SEEDS for k in groups["HCE"]]
    rest = [div[s][k]["n_diverged"] for s in READING_SEEDS for k in groups["dual and cautious"]]
    fixed = [div[s][k]["n_diverged"] for s in READING_SEEDS for k in ("NTNA", "PTNA")]
    ranks = "the ranking matches the paper's" if not swapped else (
        "the ranking matches the paper's except " + ", ".join(f"{k} ({ours[k]['rank']}, paper {paper[k]['rank']})" for k in swapped)
    )
    bullets = [
        f"**Claims:** {held_cal} of the {n_claims} hold in the calibrated reading (seeds {seeds}), "
        f"against {held_def} with the defaults.",
        f"**Size of the advantage:** UT-DUA / EKF-DUA median paired cost ratio {ratio} "
        f"(seeds {seeds}); the paper's medians give {paper_ratio:.2f}.",
        "**Magnitudes** (seed "
        f"{first}, our median / the paper's): dual and cautious "
        f"{span([scale[k] for k in groups['dual and cautious']])}, HCE "
        f"{span([scale[k] for k in groups['HCE']])}, NTNA {scale['NTNA']:.2g}, PTNA {scale['PTNA']:.2g}; "
        f"{ranks}.",
        f"**Divergence:** of {trials} trials per seed, the HCE runs diverge in {span(hce, '{}')}, "
        f"the cautious and dual runs in {span(rest, '{}')}, NTNA and PTNA in {span(fixed, '{}')}. "
        "A diverged run's cost counts as +∞ (*Diverged runs*); the paper reports no divergence.",
    ]
    return "\n".join(
        "- " + textwrap.fill(b, 76, subsequent_indent="  ", break_long_words=False, break_on_hyphens=False)
        for b in bullets
    )


# --------------------------------------------------------------- mechanism

MECHANISM_SEEDS = (1, 2, 3)
MECHANISM_TIMES = (0.0, 2.0, 10.0)
LATE = 5.0  # s: the cost after the learning transient


def series(folder, kind):
    out = {"t": [], "trace_p": [], "pose_error": []}
    for r in rows(f"{folder}/timeseries-{kind}.csv"):
        for k in out:
            out[k].append(float(r[k]))
    return out


def mechanism_data():
    """{reading: {kind: {"trace_p": {t: [per seed]}, "late_cost": [per seed]}}}."""
    data = {}
    for reading in ("rest", "speed"):
        data[reading] = {}
        for kind in ("ekf-dua", "ut-dua"):
            d = {"trace_p": {t: [] for t in MECHANISM_TIMES}, "late_cost": []}
            for s in MECHANISM_SEEDS:
                ts = series(f"compare-{reading}-{s}", kind)
                for t in MECHANISM_TIMES:
                    d["trace_p"][t].append(ts["trace_p"][min(range(len(ts["t"])), key=lambda i: abs(ts["t"][i] - t))])
                d["late_cost"].append(sum(e * e for t, e in zip(ts["t"], ts["pose_error"]) if t > LATE))
            data[reading][kind] = d
    return data


def mechanism():
    data = mechanism_data()
    label = {"rest": "from rest (defaults)", "speed": "at speed (calibrated)"}
    out = ["| reading | quantity | EKF-DUA | UT-DUA |", "|---|---|---|---|"]
    for reading, d in data.items():
        for t in MECHANISM_TIMES:
            out.append(
                f"| {label[reading]} | `trace P` at t = {t:g} s | {span(d['ekf-dua']['trace_p'][t], '{:.3g}')} "
                f"| {span(d['ut-dua']['trace_p'][t], '{:.3g}')} |"
            )
        ratio = [e / u for e, u in zip(d["ekf-dua"]["late_cost"], d["ut-dua"]["late_cost"])]
        out.append(
            f"| {label[reading]} | cost after t = {LATE:g} s, EKF-DUA / UT-DUA | {span(ratio)} | |"
        )
    return "\n".join(out)


# ------------------------------------------------------------- Section IV-B

LOST = 0.01  # m: a run whose steady-state error exceeds it is lost


def seeds_table(folder):
    out = {}
    for r in rows(f"{folder}/seeds.csv"):
        out.setdefault(r["controller"], []).append(r)
    return out


def med(rs, key):
    return statistics.median(float(r[key]) for r in rs)


def lost(rs):
    return sum(float(r["steady_state_error"]) > LOST for r in rs)


def experiment_findings():
    tr = seeds_table("experiment/tracking")
    lr = seeds_table("experiment/line-reset")
    robust = [seeds_table(f"experiment-robust/{t}") for t in ("tracking", "line-reset")]
    n = len(tr["NTNA"])
    steady = {k: med(tr[k], "steady_state_error") for k in tr}
    adaptive = [k for k in tr if k != "NTNA"]
    by_seed = []
    for i, nt in enumerate(tr["NTNA"]):
        for k in adaptive:
            r = tr[k][i]
            if float(r["steady_state_error"]) <= LOST:
                by_seed.append(float(nt["steady_state_error"]) / float(r["steady_state_error"]))
    tracking_lost = {k: lost(v) for k, v in tr.items() if lost(v)}

    def best(scheme, key):
        ks = [k for k in lr if k.startswith(scheme)]
        return min(ks, key=lambda k: med(lr[k], key))

    def dual_best_in(scheme):
        ks = [k for k in lr if k.startswith(scheme)]
        return sum(
            min(ks, key=lambda k: float(lr[k][i]["peak_error"])) == f"{scheme}-DUA" for i in range(len(lr[ks[0]]))
        )

    lines = [
        "| finding | measured | holds |",
        "|---|---|---|",
    ]
    ratio_med = [steady["NTNA"] / steady[k] for k in adaptive]
    lines.append(
        "| adaptive below the nominal computed torque in steady state (tracking) | median steady error "
        + ", ".join(f"{k} {sci(steady[k])}" for k in adaptive + ["NTNA"])
        + f": NTNA {span(ratio_med)} times higher; at least {min(by_seed):.2g} times in every seed "
        + ("" if not tracking_lost else "but the lost ones ")
        + f"| {'yes' if min(by_seed) > 1 else 'no'} |"
    )
    duals = {s: (best(s, "peak_error"), best(s, "cost")) for s in ("EKF", "UT")}
    dual_ok = all(b == (f"{s}-DUA", f"{s}-DUA") for s, b in duals.items())
    lines.append(
        "| dual has the best transient after the reset (line test) | lowest median peak error / cost: "
        + "; ".join(f"{b[0]} / {b[1]} in {s}" for s, b in duals.items())
        + "; dual has its scheme's lowest peak in "
        + " and ".join(f"{dual_best_in(s)} ({s})" for s in ("EKF", "UT"))
        + f" of {len(lr['EKF-DUA'])} seeds | {'yes' if dual_ok else 'no'} |"
    )
    between = all(
        med(lr[f"{s}-DUA"], "peak_error") < med(lr[f"{s}-CAU"], "peak_error") < med(lr[f"{s}-HCE"], "peak_error")
        for s in ("EKF", "UT")
    )
    lines.append(
        "| cautious between HCE and dual in median peak error after the reset | "
        + "; ".join(
            f"{s}: " + ", ".join(f"{m} {sci(med(lr[f'{s}-{m}'], 'peak_error'))}" for m in ("HCE", "CAU", "DUA"))
            for s in ("EKF", "UT")
        )
        + f" | {'yes' if between else 'no'} |"
    )
    lost_lr = {k: lost(v) for k, v in lr.items()}
    lines.append(
        "| only HCE loses runs after the reset | lost of "
        + f"{len(lr['EKF-HCE'])}: "
        + ", ".join(f"{k} {v}" for k, v in lost_lr.items())
        + f"; tracking: {', '.join(f'{k} {v}' for k, v in tracking_lost.items()) or 'none'} "
        + f"| {'yes' if all(v == 0 for k, v in lost_lr.items() if not k.endswith('HCE')) else 'no'} |"
    )
    ut_lower = []
    for m in ("HCE", "CAU", "DUA"):
        for key, name in (("peak_error", "peak"), ("cost", "cost")):
            ut_lower.append((f"{m} {name}", med(lr[f"UT-{m}"], key) < med(lr[f"EKF-{m}"], key)))
    ut_rule = all(v for _, v in ut_lower)
    lines.append(
        "| UT below EKF | tracking median steady error UT-DUA "
        + f"{sci(steady['UT-DUA'])}, EKF-DUA {sci(steady['EKF-DUA'])}; line test, UT lower in "
        + ", ".join(k for k, v in ut_lower if v)
        + "; EKF lower in "
        + ", ".join(k for k, v in ut_lower if not v)
        + f" | {'yes' if ut_rule else 'no, not as a rule'} |"
    )
    recover = [med(v, "recovery_after_reset_s") for v in lr.values()]
    lines.append(
        "| the time to recover within twice the steady-state error after the reset | median "
        f"{span(recover)} s across the six | |"
    )
    start = {}
    for k in ("ekf-dua", "ut-dua"):
        ts = series("experiment/line-reset", k)
        before = max(e for t, e in zip(ts["t"], ts["pose_error"]) if t < 5.0)
        start[k.upper()] = before
    lines.append(
        "| the start-up transient from `ẑ₀` is larger than the reset's (seed 0) | peak error before the "
        "reset "
        + ", ".join(f"{k} {v * 100:.2g} cm" for k, v in start.items())
        + "; after it "
        + ", ".join(f"{k} {float(lr[k][0]['peak_error']) * 100:.2g} cm" for k in start)
        + f" | {'yes' if all(v > float(lr[k][0]['peak_error']) for k, v in start.items()) else 'no'} |"
    )
    rb = {t: {k: [r["seed"] for r in v if float(r["steady_state_error"]) > LOST] for k, v in robust[i].items()}
          for i, t in enumerate(("tracking", "line test"))}
    said = "; ".join(
        f"{t}: " + (", ".join(f"{k} (seed {', '.join(v)})" for k, v in d.items() if v) or "none")
        for t, d in rb.items()
    )
    none = all(not v for d in rb.values() for v in d.values())
    lines.append(
        f"| with `--safety robust` no run is lost ({n} seeds, both experiments) | lost: {said} "
        f"| {'yes' if none else 'no'} |"
    )
    return "\n".join(lines)


# ------------------------------------------------------ dual vs baselines

DUALS = ("UT-DUA", "EKF-DUA")
BASELINES = ("PI", "CE-RLS")


def when_points():
    """{point: {"levels", "pairs", "medians": {controller: (median, diverged)}}}
    of examples/studies/when-dual-helps.toml."""
    points = study_points("when-dual-helps")
    for r in rows("when-dual-helps/study.csv"):
        ci = (float(r["median_lo"]), float(r["median_hi"])) if r["median_lo"] else None
        points[int(r["point"])].setdefault("medians", {})[r["controller"]] = (
            float(r["median"]), int(r["diverged"]), ci
        )
    return points


def setting(lv):
    period = float(lv["controller.period"]) * 1000
    load = "paper loads" if json.loads(lv["randomisation.load_mass+randomisation.load_offset"])[0][1] > 0 else "no load"
    start = "at speed" if json.loads(lv["trajectory.v0+simulation.initial_speed"])[1] == "reference" else "from rest"
    ramp = "step" if float(lv["trajectory.ramp"]) < 1 else "smooth"
    return f"{period:g} ms", load, start, ramp


def beats(p, a, b):
    return majority(p["pairs"][(a, b)])


def when_table():
    points = when_points()
    ks = ("UT-DUA", "EKF-DUA", "PI", "CE-RLS", "PTNA")
    out = [
        "| T | loads | start | reference speed | "
        + " | ".join(f"median {k}" for k in ks)
        + " | "
        + " | ".join(f"{a} vs {b}" for b in BASELINES for a in DUALS)
        + " |",
        "|---" * (4 + len(ks) + 4) + "|",
    ]
    for _, p in sorted(points.items()):
        med = []
        for k in ks:
            m, d, ci = p["medians"][k]
            cell = sci(m) + (f" [{ci[0]:.2g}, {ci[1]:.2g}]" if ci else "")
            med.append(cell.replace("inf", "∞") + (f" ({d} div)" if d else ""))
        pairs = [pair_cell(p["pairs"][(a, b)]) for b in BASELINES for a in DUALS]
        out.append("| " + " | ".join(setting(p["levels"])) + " | " + " | ".join(med) + " | " + " | ".join(pairs) + " |")
    dual_wins = [p for p in points.values() if all(any(beats(p, a, b) for a in DUALS) for b in BASELINES)]
    base_wins = [p for p in points.values() if any(all(beats_b(p, b, a) for a in DUALS) for b in BASELINES)]
    out += [
        "",
        wrap(
            f"A dual law beats both baselines (more than half of the untied paired trials, sign test "
            f"p < 0.05) at {len(dual_wins)} of the {len(points)} settings; a baseline beats both dual "
            f"laws at {len(base_wins)}."
        ),
    ]
    return "\n".join(out)


def beats_b(p, b, a):
    """Baseline `b` beats dual law `a` at point `p` (the pair is `a` vs `b`)."""
    w, n = wins(p["pairs"][(a, b)])
    return 2 * w < n and float(p["pairs"][(a, b)]["p_sign"]) < 0.05


# ------------------------------------------ baselines on the realistic plant
# docs/baselines.md, "On the realistic plant (Section IV-B)": `dualctl
# experiment all --seeds 20 --controllers pi,ce-rls` (folder
# experiment-baselines), per controller the medians of its summaries over
# the seeds (summary.json's seeds.medians) and the paired seeds of
# seeds.csv.

EXP_BASE = "experiment-baselines"
EXP_DUALS = ("UT-DUA", "EKF-DUA")


def exp_base_medians(test):
    """{controller: medians} of one test of the baselines run."""
    j = load(f"{EXP_BASE}/{test}/summary.json")
    return {m["controller"]: m for m in j["seeds"]["medians"]}


def exp_base_seeds(test):
    """{controller: [seeds.csv rows, in seed order]} of one test."""
    return seeds_table(f"{EXP_BASE}/{test}")


def exp_base_wins(test, a, b, key):
    """Seeds on which `a` has a lower `key` than `b`, and the seeds."""
    s = exp_base_seeds(test)
    pairs = list(zip(s[a], s[b]))
    return sum(float(x[key]) < float(y[key]) for x, y in pairs), len(pairs)


def exp_base_table():
    tr, lr = exp_base_medians("tracking"), exp_base_medians("line-reset")
    names = list(tr) + [k for k in lr if k not in tr]
    n = len(exp_base_seeds("tracking")["NTNA"])

    def cells(m, keys):
        if m is None:
            return ["–"] * (len(keys) + 1)
        fmt = {"median_time_saturated": "{:.2f}", "median_cost_tracking": "{:.4g}"}
        return [fmt.get(k, "").format(m[k.removesuffix("_tracking")]) or sci(m[k]) for k in keys] + [str(m["lost"])]

    # The tracking cost is the initial error's transient: four digits.
    keys_t = ("median_steady_state_error", "median_cost_tracking", "median_time_saturated")
    keys_l = ("median_peak_error", "median_steady_state_error", "median_cost")
    out = [
        "| controller | tracking: steady err [m, rad] | tracking: cost [m², rad²] | tracking: saturated [s] | tracking: lost "
        "| line: peak err after reset | line: steady err | line: cost after reset | line: lost |",
        "|---" * 9 + "|",
    ]
    for k in names:
        out.append("| " + " | ".join([k, *cells(tr.get(k), keys_t), *cells(lr.get(k), keys_l)]) + " |")
    wins = [
        f"{a} {exp_base_wins('tracking', a, b, 'steady_state_error')[0]}/{n} against {b}"
        for a in EXP_DUALS
        for b in BASELINES
    ]
    out += [
        "",
        wrap(
            f"Medians over {n} seeds (lost: steady-state error above {LOST} m). Seeds on which a dual law "
            f"has the lower steady-state error in the tracking test: " + ", ".join(wins) + "."
        ),
    ]
    return "\n".join(out)


def exp_base_findings(expect):
    """The sentences of docs/baselines.md's Section IV-B part, tested on the runs."""
    tr, lr = exp_base_medians("tracking"), exp_base_medians("line-reset")
    ts, ls = exp_base_seeds("tracking"), exp_base_seeds("line-reset")
    n = len(ts["NTNA"])
    steady = {k: m["median_steady_state_error"] for k, m in tr.items()}
    expect(
        all(steady[a] < steady[b] for a in EXP_DUALS for b in (*BASELINES, "NTNA")),
        "both dual laws track with a lower median steady-state error than PI, CE-RLS and NTNA",
    )
    expect(
        all(
            2 * exp_base_wins("tracking", a, b, "steady_state_error")[0] > n
            for a in EXP_DUALS
            for b in BASELINES
        ),
        "on most seeds, not only in the median",
    )
    expect(
        min(steady[b] for b in BASELINES) < steady["NTNA"] / 5,
        "both baselines already remove most of NTNA's steady-state error",
    )
    costs = [m["median_cost"] for m in tr.values()]
    expect(max(costs) < 1.02 * min(costs), "the tracking cost of every controller lies within 2 %")
    expect(
        tr["CE-RLS"]["median_cost"] == min(costs),
        "CE-RLS has the lowest median tracking cost",
    )
    expect(
        all(tr[b]["lost"] == 0 and lr[b]["lost"] == 0 for b in BASELINES),
        "no baseline run is lost in either test",
    )
    expect(tr["UT-DUA"]["lost"] > 0, "UT-DUA loses a tracking run to its `ẑ₀` draw")
    expect(
        all(
            len({(r["cost"], r["steady_state_error"]) for r in rows_}) == 1
            for rows_ in (ts["PI"], ts["CE-RLS"], ts["NTNA"], ls["PI"], ls["CE-RLS"])
        ),
        "the baselines and NTNA give the same run on every seed",
    )
    best = min(lr.values(), key=lambda m: m["median_cost"])["controller"]
    expect(
        best == "CE-RLS"
        and lr["CE-RLS"]["median_peak_error"] == min(m["median_peak_error"] for m in lr.values()),
        "in the line test CE-RLS has the lowest median peak error and cost",
    )
    expect(
        lr["PI"]["median_cost"] > min(lr[a]["median_cost"] for a in EXP_DUALS)
        and lr["PI"]["median_steady_state_error"] > max(lr[a]["median_steady_state_error"] for a in EXP_DUALS),
        "PI's line-test cost is above the better dual law's: its steady error along the line is larger",
    )

# ------------------------------------------- docs/baselines.md: On MuJoCo
# Read from the small files scripts/mujoco-docs.py writes and commits under
# docs/data/ (a MuJoCo Monte Carlo is too slow for docs.sh), not from the
# runs' folder: `docs.sh --check` checks the page against them.

MJ_DATA = "docs/data"
MJ_SETTINGS = (("smooth", "smooth start (5 s ramp)"), ("step", "step in the reference speed (0.1 s ramp)"))
MJ_CONTROLLERS = ("EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA", "PI", "CE-RLS")
MJ_OPPONENTS = ("PI", "CE-RLS", "NTNA", "PTNA")


def mj_rows(name):
    with open(os.path.join(MJ_DATA, name), encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def mj_meta():
    with open(os.path.join(MJ_DATA, "mujoco-baselines.json"), encoding="utf-8") as f:
        return json.load(f)


def mj_medians():
    """{(setting, controller): row of mujoco-baselines.csv}."""
    return {(r["setting"], r["controller"]): r for r in mj_rows("mujoco-baselines.csv")}


def mj_pairs():
    """{(setting, first, second): row of mujoco-baselines-pairs.csv}."""
    return {(r["setting"], r["first"], r["second"]): r for r in mj_rows("mujoco-baselines-pairs.csv")}


def mj_num(v):
    return "∞" if v == "inf" else re.sub(r"e\+0*(\d)", r"e\1", f"{float(v):.2g}")


def mj_ratio(v):
    if not v:
        return "-"
    x = float(v)
    return f"{x:.2f}" if x < 100 else f"{x:.3g}".replace("e+0", "e").replace("e+", "e")


def mj_median_cell(r):
    cell = sci(float(r["median"])).replace("inf", "∞")
    if r["median_lo"]:
        cell += f" [{mj_num(r['median_lo'])}, {mj_num(r['median_hi'])}]"
    return cell + (f" ({r['diverged']} div)" if int(r["diverged"]) else "")


def mj_slip_cell(r):
    n, k = int(r["trials"]), int(r["runs_slipping"])
    if k == 0:
        return f"0/{n} (largest peak {float(r['slip_peak_max']):.1g} m/s)"
    f = lambda key: mj_num(r[key])  # noqa: E731
    return (f"{k}/{n}: {f('slip_peak_median')} m/s, {f('slip_time_median')} s; "
            f"first at {f('slip_first_median')} s ({f('slip_first_min')}-{f('slip_first_max')}), "
            f"{float(r['ref_speed_at_first_slip_median']):.2f} m/s")


def mujoco_setup():
    """The sizes, date, commit and commands of the committed MuJoCo runs."""
    m = mj_meta()
    walls = ", ".join(f"{r['setting']} {r['wall_seconds']:.0f} s" for r in m["runs"])
    cmds = "\n".join(r["command"] for r in m["runs"])
    return (
        wrap(
            f"Generated on {m['generated']} from commit {m['commit']} (dualctl {m['dualctl_version']}, "
            f"MuJoCo {m['mujoco_version']}) by `{m['generator']}`, which ran, one core each ({walls}):"
        )
        + f"\n\n```sh\n{cmds}\n```\n\n"
        + wrap(
            f"{m['trials']} trials per setting (seed {m['seed']}: the ideal-plant study's first "
            f"{m['trials']} trial robots and initial estimates), T = {m['period'] * 1000:g} ms, "
            f"{m['duration']:g} s runs of the demanding trajectory from rest, the paper's randomised loads, "
            f"no torque limit (as the paper's simulation and the ideal-plant study); slip threshold "
            f"{m['slip_threshold']} m/s, intervals at {m['level'] * 100:g} %. The reference's peak "
            f"tangential / centripetal acceleration: "
            + ", ".join(
                f"{r['setting']} {r['reference_peak_acceleration']:.2g} / {r['reference_peak_centripetal']:.2g} m/s²"
                for r in m["runs"]
            )
            + f", against the floor's friction times g, {m['runs'][0]['floor_friction_times_g']:.3g} m/s²."
        )
    )


def mujoco_table():
    med, pairs = mj_medians(), mj_pairs()
    out = [
        "| controller | " + " | ".join(f"median C, {t}" for _, t in MJ_SETTINGS) + " |",
        "|---" * (1 + len(MJ_SETTINGS)) + "|",
    ]
    for k in MJ_CONTROLLERS:
        out.append(f"| {k} | " + " | ".join(mj_median_cell(med[(s, k)]) for s, _ in MJ_SETTINGS) + " |")
    out += [
        "",
        wrap(
            "Paired comparisons on the same trials: the trials the dual law wins, of those that are not "
            "ties, and the median paired cost ratio dual / other over the trials in which neither diverged "
            "(below 1: dual is better); **bold** where one side wins more than half of the untied trials "
            "with sign test p < 0.05 (the dual law: bold count; the other: bold ratio):"
        ),
        "",
        "| dual law vs | " + " | ".join(t.split(" (")[0] for _, t in MJ_SETTINGS) + " |",
        "|---" * (1 + len(MJ_SETTINGS)) + "|",
    ]
    for a in DUALS:
        for b in MJ_OPPONENTS:
            cells = []
            for s, _ in MJ_SETTINGS:
                r = pairs[(s, a, b)]
                w, n = wins(r)
                ratio = mj_ratio(r["median_ratio"])
                if majority(r):
                    cells.append(f"**{w}/{n}**, {ratio}")
                elif mj_loses(r):
                    cells.append(f"{w}/{n}, **{ratio}**")
                else:
                    cells.append(f"{w}/{n}, {ratio}")
            out.append(f"| {a} vs {b} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def mj_loses(r):
    """The second wins more than half of the untied trials, sign test p < 0.05."""
    w, n = wins(r)
    return 2 * w < n and float(r["p_sign"]) < 0.05


def mujoco_slip():
    med = mj_medians()
    out = [
        "| controller | " + " | ".join(t.split(" (")[0] for _, t in MJ_SETTINGS) + " |",
        "|---" * (1 + len(MJ_SETTINGS)) + "|",
    ]
    for k in MJ_CONTROLLERS:
        out.append(f"| {k} | " + " | ".join(mj_slip_cell(med[(s, k)]) for s, _ in MJ_SETTINGS) + " |")
    return "\n".join(out)


def mujoco_findings():
    """The counts the prose of "On MuJoCo" reads, per setting."""
    med, pairs = mj_medians(), mj_pairs()
    out = []
    for s_, title in MJ_SETTINGS:
        dual = [a for a in DUALS if all(majority(pairs[(s_, a, b)]) for b in BASELINES)]
        base = [b for b in BASELINES if all(mj_loses(pairs[(s_, a, b)]) for a in DUALS)]
        slipping = [k for k in MJ_CONTROLLERS if int(med[(s_, k)]["runs_slipping"])]
        n = int(med[(s_, "UT-DUA")]["trials"])
        most = [k for k in slipping if 2 * int(med[(s_, k)]["runs_slipping"]) > n]
        out.append(wrap(
            f"{title[0].upper() + title[1:]}: "
            + (f"{' and '.join(dual)} beat{'s' if len(dual) == 1 else ''} both baselines"
               if dual else "no dual law beats both baselines")
            + "; "
            + (f"{' and '.join(base)} beat{'s' if len(base) == 1 else ''} both dual laws"
               if base else "no baseline beats both dual laws")
            + f" (more than half of the untied paired trials, sign test p < 0.05). "
            + f"{len(slipping)} of the {len(MJ_CONTROLLERS)} controllers slip in some run"
            + (f", in most runs: {', '.join(most)}" if most else ", none in most runs")
            + "."
        ))
    return "\n\n".join(out)


def check_mujoco_findings():
    """The sentences of docs/baselines.md's "On MuJoCo" that state a finding in
    words, each tested on the committed MuJoCo summaries (and, where they
    compare, on this run's when-dual-helps study). Returns those that fail."""
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    med, pairs, meta = mj_medians(), mj_pairs(), mj_meta()
    T = meta["period"]
    runs = {r["setting"]: r for r in meta["runs"]}
    four = ("UT-DUA", "EKF-DUA", "PI", "CE-RLS")
    ideal = {setting(p["levels"]): p for p in when_points().values()}
    i_smooth = ideal[("50 ms", "paper loads", "from rest", "smooth")]
    i_step = ideal[("50 ms", "paper loads", "from rest", "step")]

    def ratio(s_, k, p):
        return float(med[(s_, k)]["median"]) / p["medians"][k][0]

    def beats_mj(s_, a, b):
        return majority(pairs[(s_, a, b)])

    def loses_mj(s_, a, b):
        return mj_loses(pairs[(s_, a, b)])

    expect(all(0.8 <= ratio("smooth", k, i_smooth) <= 1.25 for k in four),
           "The medians of UT-DUA, EKF-DUA, PI and CE-RLS are within a fifth of the ideal plant's at the same setting")
    expect(all(beats_b(i_smooth, "CE-RLS", a) and loses_mj("smooth", a, "CE-RLS") for a in DUALS)
           and beats_b(i_smooth, "PI", "UT-DUA") and loses_mj("smooth", "UT-DUA", "PI"),
           "On both plants CE-RLS beats both dual laws and PI beats UT-DUA")
    expect(beats(i_smooth, "EKF-DUA", "PI") and not beats_mj("smooth", "EKF-DUA", "PI")
           and not loses_mj("smooth", "EKF-DUA", "PI"),
           "EKF-DUA, which beats PI on the ideal plant, is only level with it on MuJoCo.")
    expect(all(beats_mj("smooth", a, "NTNA") and not any(beats_mj("smooth", a, b) for b in ("PI", "CE-RLS", "PTNA"))
               and loses_mj("smooth", a, "PTNA") for a in DUALS),
           "Here dual control beats only the nominal computed torque, NTNA; PTNA beats both dual laws too.")
    sm = runs["smooth"]
    expect(max(sm["reference_peak_acceleration"], sm["reference_peak_centripetal"])
           <= 0.2 * sm["floor_friction_times_g"],
           "The reference never asks for more than traction allows (its accelerations are a small fraction of the friction's)")
    expect(all(int(med[("smooth", k)]["runs_slipping"]) == 0 for k in ("NTNA", "PTNA", "PI", "CE-RLS")),
           "the four model-based controllers (NTNA, PTNA, PI, CE-RLS) never slip")
    expect(all(3 * int(med[("smooth", k)]["runs_slipping"]) >= int(med[("smooth", k)]["trials"]) for k in ADAPTIVE),
           "The six network laws slip in a third or more of the runs")
    expect(all(float(med[("smooth", k)]["slip_first_median"]) <= 2 * T
               and float(med[("smooth", k)]["ref_speed_at_first_slip_median"]) < 0.01 for k in ("EKF-HCE", "UT-HCE")),
           "the HCE laws mostly at once, in the first control periods while the reference is still at rest")
    expect(all(float(med[("smooth", k)]["slip_first_median"]) > 1.0
               and float(med[("smooth", k)]["ref_speed_at_first_slip_median"]) >= 0.75
               for k in ("EKF-CAU", "EKF-DUA", "UT-CAU", "UT-DUA")),
           "the cautious and dual laws seconds later, near the reference's top speed")
    st = runs["step"]
    expect(st["reference_peak_acceleration"] > st["floor_friction_times_g"]
           and all(int(med[("step", k)]["runs_slipping"]) == int(med[("step", k)]["trials"])
                   and float(med[("step", k)]["slip_first_max"]) <= 3 * T for k in MJ_CONTROLLERS),
           "A step in the reference speed asks for more acceleration than the floor's friction allows, and every "
           "controller slips in every run, from the first control periods on.")
    expect(all(4 * int(med[("step", k)]["diverged"]) >= int(med[("step", k)]["trials"]) for k in MJ_CONTROLLERS),
           "a quarter or more of the runs of every controller diverge, the baselines' included")
    expect(all(ratio("step", k, i_step) >= 10 for k in four),
           "the medians of UT-DUA, EKF-DUA, PI and CE-RLS are at least ten times the ideal plant's for the same setting")
    step_med = {k: float(med[("step", k)]["median"]) for k in MJ_CONTROLLERS}
    expect(min(step_med, key=step_med.get) == "CE-RLS" and all(loses_mj("step", a, "CE-RLS") for a in DUALS)
           and loses_mj("step", "UT-DUA", "PI")
           and not beats_mj("step", "EKF-DUA", "PI") and not loses_mj("step", "EKF-DUA", "PI")
           and not any(beats_mj("step", a, b) for a in DUALS for b in MJ_OPPONENTS),
           "CE-RLS keeps the lowest median and beats both dual laws, PI beats UT-DUA, and EKF-DUA against PI is not "
           "significant; no dual law wins a majority against any controller.")
    return failed


# --------------------------- docs/mujoco.md: MuJoCo beside the other plants
# The MuJoCo columns from docs/data/mujoco-section4b.csv and mujoco-mc200.csv
# (scripts/mujoco-docs.py --part mujoco-md, committed); the realistic plant's
# from this run's `experiment all --seeds 20`, the ideal plant's from this
# run's `montecarlo` restricted to its first 200 trials (those of
# `--trials 200`: a trial's draws depend on its index only).

MJ_MC_TRIALS = 200
MJ_TRIADS = (("EKF-HCE", "EKF-CAU", "EKF-DUA"), ("UT-HCE", "UT-CAU", "UT-DUA"))


def mj_md_meta():
    with open(os.path.join(MJ_DATA, "mujoco-md.json"), encoding="utf-8") as f:
        return json.load(f)


def mj_4b():
    return {(r["test"], r["controller"]): r for r in mj_rows("mujoco-section4b.csv")}


def mj_e(v):
    return f"{v:.2e}".replace("e-0", "e-").replace("e+0", "e+")


def mj_e1(v):
    """Two significant digits, the exponent as the page writes it (4.5e-4)."""
    return re.sub(r"e([+-])0*(\d)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), f"{v:.1e}")


def mj_real_4b():
    """{(test, controller): (median peak error, median steady error, lost, runs)} of
    the realistic plant (this run's experiment/*/seeds.csv)."""
    out = {}
    for test in ("tracking", "line-reset"):
        for k, rs in seeds_table(f"experiment/{test}").items():
            lost_n = sum(r["diverged"] == "true" or not float(r["steady_state_error"]) <= LOST for r in rs)
            out[(test, k)] = (med(rs, "peak_error"), med(rs, "steady_state_error"), lost_n, len(rs))
    return out


def mujoco_md_4b():
    m, real = mj_4b(), mj_real_4b()
    meta = mj_md_meta()
    out = ["| test / controller | MuJoCo | realistic plant |", "|---|---|---|"]
    for k in ("UT-DUA", "EKF-DUA", "NTNA"):
        out.append(f"| tracking, steady err {k} | {mj_e(float(m[('tracking', k)]['steady_error_median']))} m "
                   f"| {mj_e(real[('tracking', k)][1])} m |")
    for triad in MJ_TRIADS:
        cells = []
        for side in ("mujoco", "real"):
            if side == "mujoco":
                vals = [(float(m[("line-reset", k)]["peak_error_median"]), int(m[("line-reset", k)]["lost"]))
                        for k in triad]
            else:
                vals = [(real[("line-reset", k)][0], real[("line-reset", k)][2]) for k in triad]
            best = min(v for v, _ in vals)
            peaks = " / ".join(f"**{mj_e1(v)}**" if v == best else mj_e1(v) for v, _ in vals)
            cells.append(f"{peaks} (lost {' / '.join(str(n) for _, n in vals)})")
        name = triad[0].split("-")[0]
        out.append(f"| line, peak err after reset {name}-HCE / CAU / DUA | {cells[0]} | {cells[1]} |")
    n_mj = int(m[("tracking", "NTNA")]["runs"])
    n_real = real[("tracking", "NTNA")][3]
    out += ["", wrap(f"MuJoCo: {n_mj} seeds, generated on {meta['generated']} from commit {meta['commit']} "
                     f"by `{meta['generator']}`; the realistic plant: {n_real} seeds, `dualctl experiment all "
                     f"--seeds 20` of this page's docs.sh run. Medians; lost = diverged or steady error "
                     f"> {LOST} m.")]
    return "\n".join(out)


def mj_ideal_mc():
    """{controller: (median C, mean ln C over the runs that did not diverge, diverged)} of
    this run's `montecarlo`, its first 200 trials."""
    per = {}
    for r in rows("montecarlo/costs.csv"):
        if int(r["trial"]) < MJ_MC_TRIALS:
            per.setdefault(r["controller"], []).append(r)
    out = {}
    for k, rs in per.items():
        fin = [float(r["cost"]) for r in rs if r["diverged"] != "true"]
        out[k] = (statistics.median(fin), statistics.fmean(math.log(c) for c in fin), len(rs) - len(fin), len(rs))
    return out


def mujoco_md_mc():
    m = {r["controller"]: r for r in mj_rows("mujoco-mc200.csv")}
    ideal = mj_ideal_mc()
    meta = mj_md_meta()
    six = ADAPTIVE
    best_mj_med = min(float(m[k]["median"]) for k in six)
    best_mj_log = min(float(m[k]["mean_log"]) for k in six)
    best_id_med = min(ideal[k][0] for k in six)
    best_id_log = min(ideal[k][1] for k in six)

    def b(v, best, text):
        return f"**{text}**" if v == best else text

    out = ["| controller | median C MuJoCo / ideal [m²] | mean ln C MuJoCo / ideal | diverged MuJoCo / ideal "
           "| MuJoCo: runs slipping; over them, median time slipping and first slip |", "|---|---|---|---|---|"]
    for k in (*ADAPTIVE, "NTNA", "PTNA"):
        r, (im, il, idv, _) = m[k], ideal[k]
        mm, ml = float(r["median"]), float(r["mean_log"])
        out.append(
            f"| {k} | {b(mm, best_mj_med, f'{mm:.2g}')} / {b(im, best_id_med, f'{im:.2g}')} "
            f"| {b(ml, best_mj_log, f'{ml:.2f}'.replace('-', '−'))} / {b(il, best_id_log, f'{il:.2f}'.replace('-', '−'))} "
            f"| {r['diverged']} / {idv} | {r['runs_slipping']}/{r['trials']}"
            + (f"; {mj_num(r['slip_time_median'])} s, at {mj_num(r['slip_first_median'])} s |"
               if int(r["runs_slipping"]) else " |")
        )
    run = next(x for x in meta["runs"] if "montecarlo" in x["command"])
    out += ["", wrap(f"MuJoCo: generated on {meta['generated']} from commit {meta['commit']} by "
                     f"`{meta['generator']}` (`{run['command']}`, {run['wall_seconds']:.0f} s on one core of the "
                     f"shared machine); the ideal plant: the first {MJ_MC_TRIALS} trials of this page's docs.sh "
                     f"`dualctl montecarlo` (the same trial robots, seeds and `z0`). Bold: the best of the six "
                     f"adaptive laws; a run slips when |s| > {meta['slip_threshold']} m/s on either wheel.")]
    return "\n".join(out)


# ------------------------------------------------------------ fault bench


def bench_runs(folder):
    """{(fault, level): {controller: [run rows]}} of faultbench-runs.csv."""
    out = {}
    for r in rows(f"{folder}/faultbench-runs.csv"):
        out.setdefault((r["fault"], r["level"]), {}).setdefault(r["controller"].upper(), []).append(r)
    return out


def diverged(rs):
    return sum(r["diverged"] == "1" for r in rs)


def faultbench_findings():
    """The counts docs/reliability.md's reading of the fault bench cites."""
    fb, bl = bench_runs("faultbench"), bench_runs("faultbench-blind")
    seeds = len(fb[("none", "fault-free")]["EKF-HCE"])
    total = lambda cell: sum(diverged(v) for v in cell.values())
    runs = lambda cell: sum(len(v) for v in cell.values())
    per = lambda cell, ks=None: span([diverged(v) for k, v in cell.items() if ks is None or k in ks], "{}")
    hce = ("EKF-HCE", "UT-HCE")
    others = ("EKF-CAU", "EKF-DUA", "UT-CAU", "UT-DUA")
    moderate = [k for k in fb if k[1] == "moderate" and k[0] != "storm"]
    div_cells = [f"{f} {c} {diverged(v)}" for (f, lv) in moderate for c, v in fb[(f, lv)].items() if diverged(v)]
    unflagged = [f for (f, lv) in moderate if any(r["flagged"] != "1" for v in fb[(f, lv)].values() for r in v)]

    def detected(cell):
        return [r for v in cell.values() for r in v if int(r["plant_changes"]) > 0]

    def delays(cell):
        return [
            statistics.median(float(r["plant_change_delay_s"]) for r in v if int(r["plant_changes"]) > 0)
            for v in cell.values()
            if any(int(r["plant_changes"]) > 0 for r in v)
        ]

    pm, pe = fb[("payload", "moderate")], fb[("payload", "extreme")]
    rows_ = [
        ("moderate single faults: cells with a divergence", ", ".join(div_cells) or "none"),
        ("moderate single faults: rows where not every run is flagged", ", ".join(unflagged) or "none"),
        (
            "gradual-change detector, extreme payload: runs flagged, median delay per controller",
            f"{len(detected(pe))} of {runs(pe)}, {span(delays(pe))} s",
        ),
        (
            "gradual-change detector, moderate payload: runs flagged per controller, median delay",
            f"{span([sum(int(r['plant_changes']) > 0 for r in v) for v in pm.values()], '{}')} of {seeds}, "
            f"{span(delays(pm))} s",
        ),
        (
            "gradual-change detector, moderate friction: runs flagged",
            f"{len(detected(fb[('friction', 'moderate')]))} of {runs(fb[('friction', 'moderate')])}",
        ),
        (
            "gradual-change detector, fault-free: false alarms",
            f"{len(detected(fb[('none', 'fault-free')]))} of {runs(fb[('none', 'fault-free')])}",
        ),
        ("moderate storm: diverged", f"{total(fb[('storm', 'moderate')])} of {runs(fb[('storm', 'moderate')])}"),
        ("extreme storm: diverged", f"{total(fb[('storm', 'extreme')])} of {runs(fb[('storm', 'extreme')])}"),
        (
            "extreme spike, drop, clock: diverged",
            ", ".join(f"{f} {total(fb[(f, 'extreme')])}" for f in ("spike", "drop", "clock")),
        ),
        (
            "extreme jitter, friction, resets: diverged per controller",
            ", ".join(f"{f} {per(fb[(f, 'extreme')])} of {seeds}" for f in ("jitter", "friction", "resets")),
        ),
        (
            "extreme (whole-run) freeze: diverged per controller",
            f"HCE {per(fb[('freeze', 'extreme')], hce)}, the others {per(fb[('freeze', 'extreme')], others)} "
            f"of {seeds}",
        ),
        (
            "blind stop 0.5 s, extreme freeze: diverged, median peak error",
            f"HCE {per(bl[('freeze', 'extreme')], hce)}, the others {per(bl[('freeze', 'extreme')], others)} "
            f"of {seeds}; the others "
            + span([statistics.median(float(r["peak_error_m"]) for r in bl[("freeze", "extreme")][k]) for k in others],
                   "{:.2f}")
            + " m",
        ),
        (
            "blind stop 0.5 s, moderate freeze and extreme spike: median peak error",
            ", ".join(
                f"{f} "
                + span([statistics.median(float(r["peak_error_m"]) for r in v) for v in bl[(f, lv)].values()], "{:.2f}")
                + " m"
                for f, lv in (("freeze", "moderate"), ("spike", "extreme"))
            ),
        ),
        (
            "blind stop 0.5 s, moderate storm: diverged",
            f"{total(bl[('storm', 'moderate')])} of {runs(bl[('storm', 'moderate')])}",
        ),
    ]
    return "\n".join(["| reading | measured |", "|---|---|"] + [f"| {a} | {b} |" for a, b in rows_])


# ------------------------------------------------------- the prose, checked


def check_findings():
    """The sentences of docs/results.md and docs/reliability.md that state a finding in words, each
    tested on the runs. Returns the ones that no longer hold."""
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    mc = controllers("montecarlo")
    cl = claims("montecarlo")
    expect(all(c["n_diverged"] == 0 for c in mc.values()), "no run diverged")
    expect(
        all(10 <= mc["NTNA"]["median"] / mc[k]["median"] <= 1000 for k in ADAPTIVE),
        "the adaptive controllers beat NTNA by one to two orders of magnitude",
    )
    expect(min(mc.values(), key=lambda c: c["median"])["name"] == "PTNA", "PTNA is the floor")
    expect(
        all(mc[f"{s}-HCE"]["mean"] > max(mc[f"{s}-CAU"]["mean"], mc[f"{s}-DUA"]["mean"]) for s in ("EKF", "UT")),
        "HCE has ... the largest means in both schemes",
    )
    expect(cl["UT-DUA < UT-CAU < UT-HCE"]["holds"], "in the UT scheme dual < cautious < HCE, each step significant")
    expect(
        all(not cl[f"{a} beats {b}"]["holds"] and "higher" in cl[f"{a} beats {b}"]["detail"]
            and "; significant" in cl[f"{a} beats {b}"]["detail"] for a, b in UT_VS_EKF),
        "every EKF mode has a significantly lower mean `ln C` than its UT counterpart",
    )
    expect("dual vs cautious: lower (n.s.)" in cl["EKF-DUA < EKF-CAU < EKF-HCE"]["detail"],
           "in the EKF scheme dual vs cautious is not significant")

    oat = study_points("calibration-oat")
    movers = {f for i in oat for f in oat_changed(oat, i) if all(majority(oat[i]["pairs"][x]) for x in UT_VS_EKF)}
    expect(movers == {"trajectory.v0"}, "Only the speed at the start moves the ordering.")
    alone = [i for i in oat if oat_changed(oat, i) == ["simulation.initial_speed"]]
    same = lambda i: {k: (v["wins_first"], v["n"], v["median_ratio"]) for k, v in oat[i]["pairs"].items()}
    expect(alone and all(same(i) == same(0) for i in alone), "`initial_speed` has no effect on its own")
    alpha = [i for i in oat if oat_changed(oat, i) == ["controller.alpha+controller.kappa"]]
    expect(
        alpha and all(0.8 < float(oat[i]["pairs"][x]["median_ratio"]) < 1.25 for i in alpha for x in UT_VS_EKF)
        and all(float(oat[0]["pairs"][x]["median_ratio"]) > 1.25 for x in UT_VS_EKF),
        "Shrinking `α` makes the two schemes nearly coincide",
    )

    full = study_points("calibration-full")
    win = {
        (p["levels"]["trajectory.v0"], p["levels"]["simulation.initial_speed"], p["levels"]["trajectory.duration"])
        for p in full.values() if all(majority(p["pairs"][x]) for x in UT_VS_EKF)
    }
    expect(
        all(
            (lv["trajectory.v0"], "reference", lv["trajectory.duration"]) in win
            for lv in (p["levels"] for p in full.values())
            if float(lv["trajectory.v0"]) >= 1
        ),
        "UT wins in all three modes whenever the robot starts at the reference's speed with `v0 ≥ 1`",
    )
    expect(
        {(v, s) for v, s, _ in win} == {(v, s) for v, s, d in win if (v, s, "40.0") in win and (v, s, "80.0") in win},
        "The duration does not change where UT wins",
    )

    data = mechanism_data()
    r, s = data["rest"], data["speed"]
    expect(all(e < u for e, u in zip(r["ekf-dua"]["trace_p"][2.0], r["ut-dua"]["trace_p"][2.0])),
           "From rest: the EKF's `trace P` falls faster than the UKF's")
    expect(all(e > u for e, u in zip(s["ekf-dua"]["trace_p"][10.0], s["ut-dua"]["trace_p"][10.0]))
           and all(e > u for e, u in zip(s["ekf-dua"]["late_cost"], s["ut-dua"]["late_cost"])),
           "At speed: the UKF's `trace P` falls below the EKF's and UT-DUA's later cost is lower")
    # Section IV-B: the verdicts of the findings table the prose reads.
    verdict = {
        line.split(" | ")[0].lstrip("| "): line.rsplit(" | ", 1)[1].rstrip(" |")
        for line in experiment_findings().splitlines()[2:]
    }
    for finding, said in (
        ("adaptive below the nominal computed torque in steady state (tracking)", "yes"),
        ("dual has the best transient after the reset (line test)", "yes"),
        ("UT below EKF", "no, not as a rule"),
        ("the start-up transient from `ẑ₀` is larger than the reset's (seed 0)", "yes"),
    ):
        expect(verdict.get(finding) == said, f"{finding}: {said}")
    tr = seeds_table("experiment/tracking")
    lr = seeds_table("experiment/line-reset")
    rb = seeds_table("experiment-robust/line-reset")
    expect(
        any(
            min((k for k in lr if k.startswith(sc)), key=lambda k: float(lr[k][i]["peak_error"])) != f"{sc}-DUA"
            for sc in ("EKF", "UT")
            for i in range(len(lr["EKF-DUA"]))
        ),
        "Dual mode has the best transient after the reset ..., but not in every seed",
    )
    expect(
        {k for k, v in lr.items() if lost(v)} <= {"EKF-HCE", "UT-HCE"}
        and {k: lost(v) for k, v in tr.items() if lost(v)} == {"UT-DUA": 1},
        "seen in HCE after the reset and in one UT-DUA tracking run",
    )
    expect(
        any(lost(lr[k]) for k in ("EKF-HCE", "UT-HCE")) and not any(lost(rb[k]) for k in ("EKF-HCE", "UT-HCE")),
        "The core's protection layers (`--safety robust`, ...) save the HCE runs after the reset",
    )
    # docs/reliability.md's reading of the fault bench.
    fb, bl = bench_runs("faultbench"), bench_runs("faultbench-blind")
    total = lambda cell: sum(diverged(v) for v in cell.values())
    flagged = lambda cell: sum(int(r["plant_changes"]) > 0 for v in cell.values() for r in v)
    n = lambda cell: sum(len(v) for v in cell.values())
    moderate = [k for k in fb if k[1] == "moderate" and k[0] != "storm"]
    cautious_dual = ("EKF-CAU", "EKF-DUA", "UT-CAU", "UT-DUA")
    expect(sum(total(fb[k]) for k in moderate) <= 2, "Moderate single faults hardly ever diverge")
    expect(
        [f for (f, lv) in moderate if any(r["flagged"] != "1" for v in fb[(f, lv)].values() for r in v)] == ["payload"],
        "every run is flagged but in the payload row",
    )
    pm, pe = fb[("payload", "moderate")], fb[("payload", "extreme")]
    expect(flagged(pe) == n(pe), "It flags +100 kg in every run")
    expect(0.35 <= flagged(pm) / n(pm) <= 0.65, "+10 kg in about half")
    expect(flagged(fb[("none", "fault-free")]) == 0, "raises no false alarm on the fault-free runs")
    storm = fb[("storm", "moderate")]
    expect(0.05 <= total(storm) / n(storm) <= 0.2, "The moderate storm ... diverges on about one run in ten")
    expect(all(total(fb[(f, "extreme")]) == 0 for f in ("spike", "drop", "clock")),
           "a spike ..., 90 % dropped samples and a clock jump ... are survived by every run")
    expect(all(diverged(v) <= 5 for f in ("jitter", "friction", "resets") for v in fb[(f, "extreme")].values()),
           "±2 T jitter, ×10 friction and 30 resets in 30 s by all but a few of 20")
    fz, bfz = fb[("freeze", "extreme")], bl[("freeze", "extreme")]
    expect(all(diverged(fz[k]) == len(fz[k]) for k in ("EKF-HCE", "UT-HCE"))
           and all(0 < diverged(fz[k]) < len(fz[k]) for k in cautious_dual),
           "the HCE laws diverge ... and the others ... on some of the seeds")
    expect(all(diverged(bfz[k]) == 0 for k in cautious_dual)
           and all(statistics.median(float(r["peak_error_m"]) for r in bfz[k]) > 1 for k in cautious_dual),
           "with 0.5 s none of them diverges (the robot stops and stays where it was, metres from the reference)")
    expect(all(0.5 <= statistics.median(float(r["peak_error_m"]) for r in v) <= 1.5
               for f, lv in (("freeze", "moderate"), ("spike", "extreme")) for v in bl[(f, lv)].values()),
           "peak errors of about a metre on the 2 s freeze and on the extreme spike")
    expect(all(diverged(bfz[k]) == len(bfz[k]) for k in ("EKF-HCE", "UT-HCE")), "It cannot save HCE")
    # docs/baselines.md's reading of examples/studies/when-dual-helps.toml.
    when = when_points()
    slow = [p for p in when.values() if float(p["levels"]["controller.period"]) == 0.05]
    fast = [p for p in when.values() if float(p["levels"]["controller.period"]) == 0.005]
    expect(slow and all(beats_b(p, "CE-RLS", a) for p in slow for a in DUALS),
           "At the paper's T = 50 ms the certainty-equivalence baseline beats both dual laws in every setting.")
    rest = [p for p in fast if setting(p["levels"])[2] == "from rest"]
    speed = [p for p in fast if setting(p["levels"])[2] == "at speed"]
    expect(
        fast and all(beats(p, "EKF-DUA", "PI") for p in fast)
        and all(beats(p, "EKF-DUA", "CE-RLS") for p in rest)
        and not any(beats_b(p, "CE-RLS", "EKF-DUA") for p in speed)
        and not all(beats(p, "EKF-DUA", "CE-RLS") for p in speed),
        "At T = 5 ms EKF-DUA beats the PI stack in every setting, and CE-RLS whenever the robot starts "
        "from rest; at speed CE-RLS never beats it, but nor does it beat CE-RLS as a rule.",
    )
    expect(all(beats(p, "EKF-DUA", "UT-DUA") if ("EKF-DUA", "UT-DUA") in p["pairs"]
               else not beats(p, "UT-DUA", "EKF-DUA") and 2 * wins(p["pairs"][("UT-DUA", "EKF-DUA")])[0]
               < wins(p["pairs"][("UT-DUA", "EKF-DUA")])[1] for p in fast),
           "UT-DUA is behind EKF-DUA at 5 ms in every setting")
    # docs/baselines.md's reading of the fault bench with the baselines.
    fbb = bench_runs("faultbench-baselines")
    duals, bases = ("EKF-DUA", "UT-DUA"), ("PI", "CE-RLS")
    n = len(fbb[("none", "fault-free")]["PI"])
    div = lambda cell, ks: [diverged(fbb[cell][k]) for k in ks]
    expect(all(d == n for d in div(("spike", "extreme"), bases)) and not any(div(("spike", "extreme"), duals)),
           "an extreme spike diverges PI and CE-RLS in every seed and neither dual law in any")
    expect(not any(div(("storm", "moderate"), bases)) and all(div(("storm", "moderate"), duals)),
           "Under the moderate storm neither baseline diverges in any seed, while both dual laws lose some")
    expect(all(div(("friction", "extreme"), duals)) and not any(div(("friction", "extreme"), ("PI",))),
           "a ten-fold friction diverges some of the dual laws' runs while PI's fixed gains never diverge")
    expect(not any(div(("freeze", "extreme"), ("CE-RLS",)))
           and all(div(("freeze", "extreme"), ("PI", *duals))),
           "When the measurement freezes for the whole run, CE-RLS never diverges")
    # docs/baselines.md, Section IV-B on the realistic plant.
    exp_base_findings(expect)
    return failed


# ------------------------------------------------ docs/calibrate.md (issue 30)
# The full-size calibrations are too slow for CI: scripts/calibrate-docs.sh
# runs them and commits fit.json, report.md and evaluations.csv under
# docs/data/calibrate-{rest,at-speed}/ and the fitted scenarios as
# examples/scenarios/paper-fitted-{rest,at-speed}.toml. docs.sh reruns each
# fitted scenario's confirmation (`montecarlo --seed 1`) with the code of
# the day (folders fitted-rest, fitted-at-speed): the out-of-sample columns
# are read from those runs, and `check_calibrate_findings` fails when they
# differ from the committed fit.json's (then rerun calibrate-docs.sh).

CAL_READINGS = (("rest", "from rest"), ("at-speed", "at speed"), ("output-noise", "noise on y_k"))
PAPER8 = ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA"]
PAPER_MEDIANS = dict(zip(PAPER8, [1.20, 0.37, 0.27, 0.44, 0.12, 0.09, 6.36, 0.003]))
PAPER_RANKS = dict(zip(ADAPTIVE, [6, 4, 3, 5, 2, 1]))


def cal_fit(reading):
    with open(f"docs/data/calibrate-{reading}/fit.json", encoding="utf-8") as f:
        return json.load(f)


def cal_evaluations(reading):
    with open(f"docs/data/calibrate-{reading}/evaluations.csv", encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def cal_out(reading):
    """{controller: stats.json row} of this run's confirmation of the fitted reading."""
    return controllers(f"fitted-{reading}")


def cal_factor(ours, paper):
    return max(ours / paper, paper / ours) if 0 < ours < math.inf else math.inf


def cal_goal(reading):
    """The issue's goal, out of sample: (medians within 2x, ranks equal, claims the paper's way,
    largest diverged fraction, peak speed)."""
    out, fit = cal_out(reading), cal_fit(reading)
    far = [k for k in PAPER8 if cal_factor(out[k]["median"], PAPER_MEDIANS[k]) > 2]
    ranks = all(out[k]["rank"] == PAPER_RANKS[k] for k in ADAPTIVE)
    div = max(out[k]["n_diverged"] / out[k]["n"] for k in PAPER8)
    return far, ranks, fit["confirmation"]["claims_in_direction"], div, fit["confirmation"]["peak_speed"]


def calibrate_fitted():
    fits = {r: cal_fit(r) for r, _ in CAL_READINGS}
    keys = fits["rest"]["keys"]
    out = ["| key | bounds | " + " | ".join(f"fitted, {t}" for _, t in CAL_READINGS) + " |",
           "|---" * (2 + len(CAL_READINGS)) + "|"]
    for i, k in enumerate(keys):
        lo, hi = fits["rest"]["bounds"][i]
        out.append(f"| `{k}` | [{lo:g}, {hi:g}] | " + " | ".join(f"{fits[r]['fitted'][i]:.4g}" for r, _ in CAL_READINGS) + " |")
    out.append("")
    out.append(wrap(
        "Fitted in " + ", ".join(
            f"{fits[r]['evaluations']} evaluations ({t}; {fits[r]['iterations']} Nelder-Mead iterations)"
            for r, t in CAL_READINGS
        ) + f", each a Monte Carlo of {fits['rest']['trials']} trials at seed {fits['rest']['seed']}; "
        f"confirmed on {fits['rest']['confirm_trials']} fresh trials at seed {fits['rest']['confirm_seed']}."
    ))
    return "\n".join(out)


def calibrate_table():
    head = "| controller | paper | " + " | ".join(
        f"{t}: fit | {t}: out of sample" for _, t in CAL_READINGS
    ) + " |"
    out = [head, "|---" * (2 + 2 * len(CAL_READINGS)) + "|"]
    fits = {r: {row["controller"]: row for row in cal_fit(r)["table_ii"]} for r, _ in CAL_READINGS}
    outs = {r: cal_out(r) for r, _ in CAL_READINGS}

    def cell(m, div, rank):
        c = sci(m).replace("inf", "∞")
        if rank is not None:
            c += f", rank {rank}"
        return c + (f" ({div} div)" if div else "")

    for k in PAPER8:
        cells = [k, f"{PAPER_MEDIANS[k]:g}" + (f", rank {PAPER_RANKS[k]}" if k in PAPER_RANKS else "")]
        for r, _ in CAL_READINGS:
            f, o = fits[r][k], outs[r][k]
            cells.append(cell(f["fit"][0], f["fit_diverged"], f["fit_rank"]))
            cells.append(cell(o["median"], o["n_diverged"], o["rank"]))
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    out.append("| | " + " | ".join(f"{t}: fit | {t}: out of sample" for _, t in CAL_READINGS) + " |")
    out.append("|---" * (1 + 2 * len(CAL_READINGS)) + "|")
    fit_of = {r: cal_fit(r) for r, _ in CAL_READINGS}
    for label, key, fmt in [
        ("loss", "loss", "{:.3g}"),
        ("its statistics' part", "statistics_loss", "{:.3g}"),
        ("claims the paper's way, of 6", "claims_in_direction", "{}"),
        ("claims that hold (significant), of 6", "claims_held", "{}"),
        ("ranks' distance from the paper's", "rank_distance", "{}"),
        ("largest diverged fraction", "diverged_fraction", "{:.3g}"),
        ("reference peak speed (m/s)", "peak_speed", "{:.3g}"),
    ]:
        cells = []
        for r, _ in CAL_READINGS:
            cells += [fmt.format(fit_of[r]["fit"][key]), fmt.format(fit_of[r]["confirmation"][key])]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def calibrate_claims():
    out = ["| claim | " + " | ".join(f"{t}: fit | {t}: out of sample" for _, t in CAL_READINGS) + " |",
           "|---" * (1 + 2 * len(CAL_READINGS)) + "|"]
    fits = {r: cal_fit(r)["claims"] for r, _ in CAL_READINGS}
    way = lambda ok: "the paper's way" if ok else "against"  # noqa: E731
    for i, c in enumerate(fits["rest"]):
        cells = [c["claim"]]
        for r, _ in CAL_READINGS:
            x = fits[r][i]
            cells += [f"{x['fit']} ({way(x['fit_in_direction'])})",
                      f"{x['confirmation']} ({way(x['confirmation_in_direction'])})"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def calibrate_goal():
    out = ["| reading | medians beyond 2x the paper's | ranks equal | claims the paper's way | "
           "largest diverged fraction | peak speed (m/s) | goal |", "|---|---|---|---|---|---|---|"]
    for r, t in CAL_READINGS:
        far, ranks, claims_, div, peak = cal_goal(r)
        met = not far and ranks and claims_ == 6 and div <= 0.01 and 0.9 <= peak <= 1.2
        out.append(f"| {t} | {', '.join(far) or 'none'} | {'yes' if ranks else 'no'} | {claims_} of 6 | "
                   f"{div:.3g} | {peak:.3g} | {'reached' if met else 'not reached'} |")
    return "\n".join(out)


def cal_front():
    """The Pareto front of the evaluations of every fit (in sample): the largest factor between an
    eight's median and the paper's against the claims the paper's way, each point's reading."""
    pts = []
    for r, t in CAL_READINGS:
        for e in cal_evaluations(r):
            meds = [float(e[f"median_{k.lower()}"]) for k in PAPER8]
            worst = max(cal_factor(m, PAPER_MEDIANS[k]) for m, k in zip(meds, PAPER8))
            pts.append((worst, int(e["claims_in_direction"]), float(e["diverged_fraction"]),
                        float(e["peak_speed_m_s"]), t, int(e["evaluation"])))
    front = []
    for c in range(6, -1, -1):
        ok = [p for p in pts if p[1] >= c and p[2] <= 0.01 and 0.9 <= p[3] <= 1.2]
        if ok:
            best = min(ok, key=lambda p: (p[0], -p[1]))
            if not front or best[0] < front[-1][0]:
                front.append(best)
    return front, len(pts)


def calibrate_pareto():
    front, n = cal_front()
    out = ["| claims the paper's way (at least) | largest factor between a median and the paper's | reading | "
           "evaluation | largest diverged fraction |", "|---|---|---|---|---|"]
    for worst, c, div, _peak, t, i in front:
        out.append(f"| {c} | {worst:.3g} | {t} | {i} | {div:.3g} |")
    out.append("")
    out.append(wrap(
        f"Over the {n} evaluations of the {len(CAL_READINGS)} fits (in sample: {cal_fit('rest')['trials']} trials each), "
        "those within the constraints (peak speed in [0.9, 1.2] m/s, at most 1 % diverged); a row is an "
        "evaluation no other beats on both counts."
    ))
    return "\n".join(out)


def check_calibrate_findings():
    """The committed fits against today's code, and the page's sentences."""
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    for r, t in CAL_READINGS:
        fit, out = cal_fit(r), cal_out(r)
        same = all(out[k]["median"] == fit["confirmation"]["medians"][i] for i, k in enumerate(PAPER8))
        expect(same, f"the committed calibration ({t}) is today's code's: its confirmation medians equal "
                     f"montecarlo --scenario examples/scenarios/paper-fitted-{r}.toml --seed 1 "
                     f"(rerun bash scripts/calibrate-docs.sh)")
    goals = {r: cal_goal(r) for r, _ in CAL_READINGS}
    expect(not any(not g[0] and g[1] and g[2] == 6 and g[3] <= 0.01 for g in goals.values()),
           "No reading reaches the goal out of sample")
    fits = {r: cal_fit(r) for r, _ in CAL_READINGS}
    expect(all(f["confirmation"]["claims_in_direction"] < f["fit"]["claims_in_direction"]
               or f["confirmation"]["diverged_fraction"] > f["fit"]["diverged_fraction"] for f in fits.values()),
           "In every reading the fresh trials undo part of the fit")
    rest, speed = fits["rest"], fits["at-speed"]
    front, _ = cal_front()
    by_claims = {c: (round(w, 1), t) for w, c, _d, _p, t, _i in front}
    expect(by_claims == {4: (2.8, "from rest"), 5: (4.6, "noise on y_k")}
           and cal_factor(cal_out("output-noise")["NTNA"]["median"], PAPER_MEDIANS["NTNA"]) > 2,
           "The front of the three fits' evaluations (in sample) has two points: four claims the paper's way with "
           "the worst median within a factor of 2.8 of the paper's (from rest), and five claims with the worst "
           "within 4.6 (noise on y_k, where NTNA's median moves far above the paper's); no evaluation within the "
           "constraints has all six.")
    rt = {row["controller"]: row for row in rest["table_ii"]}
    expect(round(rt["UT-DUA"]["fit"][0], 3) == 0.092 and rt["UT-DUA"]["fit_rank"] == 1
           and round(cal_out("rest")["UT-DUA"]["median"], 3) == 0.136 and cal_out("rest")["UT-DUA"]["rank"] == 3
           and rest["fit"]["claims_in_direction"] - rest["confirmation"]["claims_in_direction"] == 2
           and round(cal_out("rest")["UT-HCE"]["n_diverged"] / cal_out("rest")["UT-HCE"]["n"], 3) == 0.022,
           "from rest, UT-DUA's in-sample median of 0.092 (the paper's 0.09, rank 1) is 0.136 and rank 3 on "
           "fresh trials, two claims turn against the paper and 2.2 % of UT-HCE's runs diverge")
    expect(speed["fitted"][speed["keys"].index("trajectory.v0")] == 0.0,
           "the fit at speed moved the start to rest (v0 = 0)")
    expect(not any(c["confirmation_in_direction"] for c in speed["claims"][:3]),
           "UT loses all three comparisons with EKF")
    expect(cal_factor(cal_out("at-speed")["NTNA"]["median"], PAPER_MEDIANS["NTNA"]) < 1.1,
           "NTNA's median out of sample is within 10 % of the paper's 6.36")
    expect(all(not f["claims"][5]["confirmation_in_direction"] for f in fits.values()),
           "The paper's \"all 15 pairwise differences significant\" fails in every reading here")
    return failed


# ------------------------------ docs/calibrate.md: Section IV-B's open parts
# `experiment tracking --seeds 20` in each reading of IVB_READINGS and
# `experiment line-reset --seeds 20` with two reset draws (folders ivb-*,
# docs.sh): UT-DUA against EKF-DUA per seed, and how close their torques
# are on seed 0 (the time series).

IVB_READINGS = (
    ("default", "the defaults (Fig. 9 a: 0.2 m/s, initial error (0.2 m, 0.2 m, 0.3 rad))"),
    ("v05", "tracking reference at 0.5 m/s (`--v-max 0.5`)"),
    ("v1", "tracking reference at 1 m/s (`--v-max 1.0`)"),
    ("no-error", "no initial error (`--initial-error 0,0,0`)"),
    ("lag10", "inner torque loop 10 ms (`--lag-ms 10`)"),
    ("x1", "encoder x1 (`--encoder-mode x1`)"),
    ("command", "the estimator told the commanded torque (`--applied-torque command`)"),
    ("ideal", "every realistic effect off (`--ideal`)"),
)


def sign_p(w, n):
    """Two-sided sign test (binomial, 1/2) of `w` wins in `n`."""
    k = min(w, n - w)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def ivb_pair(folder, a, b, key):
    s = seeds_table(folder)
    pairs = list(zip(s[a], s[b]))
    w = sum(float(x[key]) < float(y[key]) for x, y in pairs)
    ratio = statistics.median(float(x[key]) / float(y[key]) for x, y in pairs)
    return w, len(pairs), ratio


def ivb_torque_gap(folder):
    """RMS of tau_UT - tau_EKF over RMS of tau_EKF, seed 0."""
    tu, te = rows(f"{folder}/timeseries-ut-dua.csv"), rows(f"{folder}/timeseries-ekf-dua.csv")
    d = sum((float(a["tau_r"]) - float(b["tau_r"])) ** 2 + (float(a["tau_l"]) - float(b["tau_l"])) ** 2
            for a, b in zip(tu, te))
    m = sum(float(b["tau_r"]) ** 2 + float(b["tau_l"]) ** 2 for b in te)
    return math.sqrt(d / m)


def ivb_lost(folder, k):
    rs = seeds_table(folder)[k]
    return sum(r["diverged"] == "true" or not float(r["steady_state_error"]) <= LOST for r in rs)


def ivb_table():
    out = ["| reading | UT-DUA's steady error below EKF-DUA's | median ratio UT / EKF | UT-DUA's cost below "
           "EKF-DUA's | median ratio | lost UT / EKF | torque gap, seed 0 |", "|---" * 7 + "|"]
    for name, title in IVB_READINGS:
        f = f"ivb-{name}"
        ws, n, rs_ = ivb_pair(f, "UT-DUA", "EKF-DUA", "steady_state_error")
        wc, _, rc = ivb_pair(f, "UT-DUA", "EKF-DUA", "cost")
        cell = lambda w: f"{w}/{n} (p = {sign_p(w, n):.2g})"  # noqa: E731
        out.append(f"| {title} | {cell(ws)} | {rs_:.2f} | {cell(wc)} | {rc:.4f} | "
                   f"{ivb_lost(f, 'UT-DUA')} / {ivb_lost(f, 'EKF-DUA')} | {ivb_torque_gap(f):.3f} |")
    out += ["", "| line test, reset draw | mode | UT's peak error after the reset below EKF's | median ratio UT / EKF |",
            "|---|---|---|---|"]
    for name, title in (("line", "σ² = 0.025 (the default)"), ("line-var01", "σ² = 0.1 (`--reset-variance 0.1`)")):
        for mode in ("HCE", "CAU", "DUA"):
            w, n, r = ivb_pair(f"ivb-{name}", f"UT-{mode}", f"EKF-{mode}", "peak_error")
            out.append(f"| {title} | {mode} | {w}/{n} (p = {sign_p(w, n):.2g}) | {r:.2f} |")
    out += ["", wrap(
        "Seeds out of 20 on which UT's figure is below EKF's, with the two-sided sign test's p; lost: steady "
        f"error above {LOST} m or diverged; the torque gap: the RMS of the difference of the two laws' "
        "applied torques over the RMS of EKF-DUA's, on the seed-0 run."
    )]
    return "\n".join(out)


def check_ivb_findings():
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    sig_ut = []
    for name, _ in IVB_READINGS:
        for key in ("steady_state_error", "cost"):
            w, n, _ = ivb_pair(f"ivb-{name}", "UT-DUA", "EKF-DUA", key)
            sig_ut.append(2 * w > n and sign_p(w, n) < 0.05)
    expect(not any(sig_ut), "In no reading does UT-DUA beat EKF-DUA on a significant majority of the seeds")
    expect(all(ivb_lost(f"ivb-{v}", k) == 20 for v in ("v05", "v1") for k in ("UT-DUA", "EKF-DUA")),
           "at 0.5 and 1 m/s the tracking test loses every run of both laws")
    w, n, r = ivb_pair("ivb-no-error", "UT-DUA", "EKF-DUA", "steady_state_error")
    expect(2 * w > n and r < 1 and sign_p(w, n) >= 0.05,
           "Without the initial error UT-DUA has the lower steady error on most seeds, not significantly")
    wi, ni, _ = ivb_pair("ivb-ideal", "UT-DUA", "EKF-DUA", "steady_state_error")
    gaps = {name: ivb_torque_gap(f"ivb-{name}") for name, _ in IVB_READINGS}
    expect(gaps["ideal"] < 0.1 and 2 * wi < ni and sign_p(wi, ni) < 0.05,
           "With every realistic effect off the two laws' torques are within a tenth of each other, and EKF-DUA "
           "still has the lower steady error on most seeds, significantly")
    realistic = [ivb_pair(f"ivb-{name}", "UT-DUA", "EKF-DUA", key)
                 for name, _ in IVB_READINGS if name != "ideal" for key in ("steady_state_error", "cost")]
    expect(all(sign_p(w, n) >= 0.05 for w, n, _ in realistic),
           "no realistic reading's count is significant either way")
    expect(all(g > 5 * gaps["ideal"] for k, g in gaps.items() if k != "ideal"),
           "on the realistic plant the gap is many times larger")
    line = [ivb_pair(f"ivb-{v}", "UT-DUA", "EKF-DUA", "peak_error") for v in ("line", "line-var01")]
    expect(all(2 * w < n and r > 1 for w, n, r in line),
           "in the line test, after either reset draw, UT-DUA has the larger peak error on most seeds")
    return failed


# --------------------------- docs/calibrate.md: EKF's dual mode vs cautious
# examples/studies/dual-vs-cautious.toml (folder dual-vs-cautious): Q3/Q1
# swept in both readings; per point the paired sign test of dual against
# cautious in each scheme (pairs.csv), the claims' Games-Howell verdict on
# that step (claims.csv) and the unpaired Welch t of the mean ln C (the
# points' stats.json).

DVC = "dual-vs-cautious"
DVC_READING = "trajectory.v0+simulation.initial_speed"


def dvc_points():
    """[(q3, reading, {(first, second): pairs row}, {claim: claims row}, {name: stats row})], in point order."""
    pairs, claims_ = rows(f"{DVC}/pairs.csv"), rows(f"{DVC}/claims.csv")
    out = []
    for i in sorted({int(r["point"]) for r in pairs}):
        pr = [r for r in pairs if int(r["point"]) == i]
        cr = [r for r in claims_ if int(r["point"]) == i]
        st = {c["name"]: c for c in load(f"{DVC}/points/{i:03d}/stats.json")["controllers"]}
        reading = "from rest" if '"rest"' in pr[0][DVC_READING] else "at speed"
        out.append((float(pr[0]["controller.q3_ratio"]), reading, {(r["first"], r["second"]): r for r in pr},
                    {r["claim"]: r for r in cr}, st))
    return out


def dvc_welch(st, a, b):
    x, y = st[a], st[b]
    return (x["log_mean"] - y["log_mean"]) / math.sqrt(x["log_sd"] ** 2 / x["n"] + y["log_sd"] ** 2 / y["n"])


def dvc_gh(claims_, scheme):
    """The Games-Howell verdict on dual vs cautious in `scheme`, from the claim's detail."""
    c = claims_[f"{scheme}-DUA < {scheme}-CAU < {scheme}-HCE"]
    m = re.search(r"dual vs cautious: (lower|higher) \(([^)]*)\)", c["detail"])
    return f"{m.group(1)}, {m.group(2)}"


def dual_vs_cautious_table():
    out = ["| Q3/Q1 | reading | EKF: dual wins, sign p, median ratio | EKF: Welch t of mean ln C | "
           "EKF: Games-Howell | UT: dual wins, sign p, median ratio | UT: Games-Howell |", "|---" * 7 + "|"]
    pts = dvc_points()
    for q3, reading, pairs, claims_, st in pts:
        cells = [f"{q3:g}", reading]
        for scheme in ("EKF", "UT"):
            r = pairs[(f"{scheme}-DUA", f"{scheme}-CAU")]
            w, n = wins(r)
            p = float(r["p_sign"])
            mark = "**" if p < 0.05 else ""
            cells.append(f"{mark}{w}/{n}, p = {p:.2g}{mark}, {float(r['median_ratio']):.2f}")
            if scheme == "EKF":
                cells.append(f"{dvc_welch(st, 'EKF-DUA', 'EKF-CAU'):.2f}")
            cells.append(dvc_gh(claims_, scheme))
        out.append("| " + " | ".join(cells) + " |")
    diffs = [abs(st["EKF-DUA"]["log_mean"] - st["EKF-CAU"]["log_mean"]) for *_, st in pts]
    sds = [st[k]["log_sd"] for *_, st in pts for k in ("EKF-DUA", "EKF-CAU")]
    ekf = [float(p[("EKF-DUA", "EKF-CAU")]["median_ratio"]) for _, _, p, _, _ in pts]
    ut = [float(p[("UT-DUA", "UT-CAU")]["median_ratio"]) for _, _, p, _, _ in pts]
    n = int(pts[0][4]["EKF-DUA"]["n"])
    out += ["", wrap(
        f"{n} trials per point (the same at every point); bold: the dual mode wins more than half of the "
        f"untied paired trials with sign test p < 0.05. Over the sweep, EKF's median paired ratio dual / "
        f"cautious lies in {min(ekf):.2f}-{max(ekf):.2f}, UT's in {min(ut):.2f}-{max(ut):.2f}; the "
        f"difference of EKF's mean ln C between the modes is at most {max(diffs):.2f}, while the standard "
        f"deviation of ln C between trials is {min(sds):.2f}-{max(sds):.2f}."
    )]
    return "\n".join(out)


def check_dvc_findings():
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    pts = dvc_points()
    sig = lambda p, scheme: majority(p[(f"{scheme}-DUA", f"{scheme}-CAU")])  # noqa: E731
    paper = [p for q3, _, p, _, _ in pts if q3 == -0.8]
    expect(len(paper) == 2 and all(sig(p, "EKF") for p in paper),
           "At the paper's Q3 = -0.8 Q1 EKF-DUA beats EKF-CAU on the same trials in both readings")
    expect(not any("significant" == dvc_gh(c, "EKF").split(", ")[1] for _, _, _, c, _ in pts),
           "the Games-Howell comparison the claims use finds no significant difference between EKF's dual "
           "and cautious modes at any Q3 in either reading")
    expect(all(abs(dvc_welch(st, "EKF-DUA", "EKF-CAU")) < 1.96 for *_, st in pts),
           "even an unpaired Welch t on the two modes alone stays below 1.96 everywhere")
    diffs = [abs(st["EKF-DUA"]["log_mean"] - st["EKF-CAU"]["log_mean"]) for *_, st in pts]
    sds = [st[k]["log_sd"] for *_, st in pts for k in ("EKF-DUA", "EKF-CAU")]
    expect(3 * max(diffs) < min(sds), "the spread of ln C between trials is several times the dual mode's effect")
    expect(sum(sig(p, "UT") for _, _, p, _, _ in pts) > sum(sig(p, "EKF") for _, _, p, _, _ in pts),
           "UT's dual mode wins its paired comparison at more points of the sweep than EKF's")
    return failed


# --------------------------- docs/calibrate.md: how much each scheme probes
# `dualctl probing` in the default reading (probing-rest) and the calibrated
# one (probing-speed): probing.csv (per 1 s bin, the median over the trials
# of the RMS probing |tau_dual - tau_CAU| and caution |tau_CAU - tau_HCE|),
# probing.json (per controller).

PROBING = (("probing-rest", "from rest"), ("probing-speed", "at speed"))
PROBING_BINS = (0, 1, 4, 9, 19, 39)


def probing_bins(folder, label):
    """{t_start: row} of probing.csv for controller `label`."""
    return {int(float(r["t_start_s"])): r for r in rows(f"{folder}/probing.csv") if r["controller"] == label}


def probing_summary(folder, label):
    return next(s for s in load(f"{folder}/probing.json")["summaries"] if s["controller"] == label)


def probing_table():
    head = " | ".join(f"{b}-{b + 1} s" for b in PROBING_BINS)
    out = [f"| reading | controller | RMS probing, N m: {head} | probing / caution: 0-1 s, 1-10 s | "
           "half / 90 % of the probing by, s | dual < cautious | median ratio dual / cautious |",
           "|---" * (6 + len(PROBING_BINS)) + "|"]
    for folder, reading in PROBING:
        for label in ("EKF-DUA", "UT-DUA"):
            b, s = probing_bins(folder, label), probing_summary(folder, label)
            levels = " | ".join(sci(float(b[t]["probing_median_nm"])) for t in PROBING_BINS)
            later = [float(b[t]["probing_over_caution_median"]) for t in range(1, 10)]
            out.append(
                f"| {reading} | {label} | {levels} | {float(b[0]['probing_over_caution_median']):.2f}, "
                f"{min(later):.3f}-{max(later):.3f} | {s['probing_half_median']:.2f} / {s['probing_ninety_median']:.2f} | "
                f"{s['dual_wins']}/{s['pairs']} | {s['median_ratio']:.2f} |")
    n = load("probing-rest/probing.json")["trials"]
    out += ["", wrap(
        f"{n} trials per reading, Q3 = -0.8 Q1; per 1 s bin the median over the trials of the RMS probing "
        "|τ_dual − τ_CAU| in the bin (the cautious law's torque from the same state); probing / caution: the "
        "median of the bin's RMS probing over its RMS caution |τ_CAU − τ_HCE| (in 1-10 s the range of the "
        "nine bins); half / 90 %: the median time by which that share of a run's Σ p² was spent; dual < "
        "cautious: the trials in which the dual run costs less than the same trial's cautious run, of those "
        "not tied."
    )]
    return "\n".join(out)


def check_probing_findings():
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    sums = {(f, l): probing_summary(f, l) for f, _ in PROBING for l in ("EKF-DUA", "UT-DUA")}
    expect(all(s["probing_half_median"] <= 0.1 for s in sums.values()),
           "half of a run's probing is spent in its first two instants")
    ratio = [min(float(probing_bins(f, "UT-DUA")[t]["probing_median_nm"])
                 / float(probing_bins(f, "EKF-DUA")[t]["probing_median_nm"]) for t in range(1, 5))
             for f, _ in PROBING]
    expect(all(r >= 10 for r in ratio),
           "From the first second to the fifth UT-DUA probes at least ten times as much as EKF-DUA")
    expect(sums[("probing-rest", "UT-DUA")]["probing_ninety_median"]
           > 10 * sums[("probing-rest", "EKF-DUA")]["probing_ninety_median"],
           "from rest UT takes more than ten times as long as EKF to spend nine tenths of its probing")
    later = [float(probing_bins(f, l)[t]["probing_over_caution_median"])
             for f, _ in PROBING for l in ("EKF-DUA", "UT-DUA") for t in range(1, 40)]
    first = [float(probing_bins(f, l)[0]["probing_over_caution_median"])
             for f, _ in PROBING for l in ("EKF-DUA", "UT-DUA")]
    expect(all(abs(r - 0.8) < 0.016 for r in later),
           "after the first second both laws give back four fifths of their caution")
    expect(all(r < 0.2 for r in first), "in the first second about a tenth")
    expect(all(sums[(f, "UT-DUA")]["dual_wins"] > sums[(f, "EKF-DUA")]["dual_wins"] for f, _ in PROBING),
           "UT's dual mode beats its cautious mode on more trials than EKF's in both readings")
    return failed


# --------------------------- docs/performance.md, README: issue 31's measurements
# Committed files under docs/data/, written by the benchmarks (outside CI:
# they need a quiet, pinned core): perf-tail.csv (cargo bench --bench tail),
# perf-realtime.txt (crates/bench/realtime/run.sh's output),
# perf-realtime.txt (its output), perf-merge.json and perf-merge-before.txt (cargo bench --bench merge_scale,
# today's and the code before issue 31's).


def perf_tail():
    """(rows of perf-tail.csv, {setting: value} of its comment lines)."""
    with open("docs/data/perf-tail.csv", encoding="utf-8") as f:
        lines = f.read().splitlines()
    meta = dict(l[2:].split(" ", 1) for l in lines if l.startswith("# "))
    data = list(csv.DictReader([l for l in lines if not l.startswith("#")]))
    return data, meta


def perf_realtime():
    """The RESULT lines of crates/bench/realtime/run.sh's output (unedited), each with the run's load."""
    with open("docs/data/perf-realtime.txt", encoding="utf-8") as f:
        text = f.read()
    load = re.search(r"^== machine: .*; load ([\d.]+)", text, re.M).group(1)
    return [dict(json.loads(m), load=load) for m in re.findall(r"^RESULT (.*)$", text, re.M)]


def perf_merge():
    with open("docs/data/perf-merge.json", encoding="utf-8") as f:
        after = json.load(f)
    with open("docs/data/perf-merge-before.txt", encoding="utf-8") as f:
        text = f.read()
    num = lambda pat: float(re.search(pat, text).group(1))  # noqa: E731
    before = {"read_check_s": num(r"read \+ check \d+ rows: ([\d.]+) s"),
              "statistics_s": num(r"Games-Howell\): ([\d.]+) s"),
              "write_s": num(r"report\.md\): ([\d.]+) s")}
    before["total_s"] = before["read_check_s"] + before["write_s"]
    return before, after


def us(ns):
    return f"{float(ns) / 1000:.2f}"


def perf_tail_table():
    data, meta = perf_tail()
    out = ["| controller | median, µs | p99 | p99.9 | p99.99 | max | p99.99 / median | slowest step's own median / median |",
           "|---|---|---|---|---|---|---|---|"]
    for r in data:
        out.append(f"| {r['controller']} | {us(r['median_ns'])} | {us(r['p99_ns'])} | {us(r['p999_ns'])} | "
                   f"{us(r['p9999_ns'])} | {us(r['max_ns'])} | {float(r['p9999_over_median']):.1f} | "
                   f"{float(r['data_slowest_over_median']):.2f} |")
    n = int(data[0]["steps"])
    out += ["", wrap(
        f"{n:,} steps per controller, each timed alone, on core "
        f"{meta['cpu']} under {meta['policy']} (load {meta['load']}; the clock's own cost {meta['timer_ns']} ns, "
        f"not subtracted). The machine alone, before the steps: {meta['interruptions_per_s']} interruptions "
        f"of more than 2 µs per second, median {us(meta['interruption_median_ns'])} µs, the longest "
        f"{us(meta['interruption_max_ns'])} µs."
    )]
    return "\n".join(out)


def perf_realtime_table():
    out = ["| controller | rate | wall time | steps | deadlines missed | wake-up latency p50 / p99.99 / max, µs | "
           "step p50 / p99.99 / max, µs | worst release to torque, µs |",
           "|---|---|---|---|---|---|---|---|"]
    for r in perf_realtime():
        out.append(f"| {r['kind'].upper()} | {r['rate_hz']:g} Hz | {r['seconds']:g} s | {r['steps']} | {r['missed']} | "
                   f"{us(r['wake_p50_ns'])} / {us(r['wake_p9999_ns'])} / {us(r['wake_max_ns'])} | "
                   f"{us(r['step_p50_ns'])} / {us(r['step_p9999_ns'])} / {us(r['step_max_ns'])} | {us(r['worst_ns'])} |")
    r0 = perf_realtime()[0]
    out += ["", wrap(f"Load {r0['load']} at the start. The controller thread: {r0['controller']}; the plant thread (1 kHz): {r0['plant']}; memory "
                     f"{'locked' if r0['memory_locked'] else 'not locked'}. A deadline is missed when the torque "
                     "is published after the next release.")]
    return "\n".join(out)


def perf_merge_table():
    before, after = perf_merge()
    out = ["| phase | before | now |", "|---|---|---|"]
    for key, name in (("read_check_s", "read and check the shards"),
                      ("statistics_s", "the statistics alone (inside the write)"),
                      ("write_s", "write: costs.csv, statistics, figures, report.md"),
                      ("total_s", "read, check and write")):
        out.append(f"| {name} | {before[key]:.1f} s | **{after[key]:.1f} s** |")
    # crates/bench/merge-cli.sh with OTHER= the binary of the commit before
    # this session's merge work, its output unedited.
    ab_text = open("docs/data/perf-merge-ab.txt", encoding="utf-8").read()
    ab = [float(r) for r in re.findall(r"^ROUND \d+ this [\d.]+ s other [\d.]+ s ratio ([\d.]+)$", ab_text, re.M)]
    ab_load = re.search(r"^== machine: .*; load ([\d.]+)", ab_text, re.M).group(1)
    ab_other = re.search(r"then OTHER \((.*)\), after", ab_text).group(1)
    runs = after.get("runs", 1)
    each = ", ".join(f"{t:.1f}" for t in after.get("total_s_runs", [after["total_s"]]))
    out += ["", wrap(f"{after['trials']:,} synthetic trials in {after['shards']} shards ({after['costs_mb']:.0f} MB of "
                     f"costs.csv), {after['threads']} threads, load {after['load']}. Now: the median of {runs} "
                     f"run{'s' if runs != 1 else ''} on the same shards (read, check and write: {each} s)."),
            "", wrap(f"`dualctl merge` end to end against another build, `{ab_other}` "
                     f"(`OTHER={ab_other} bash crates/bench/merge-cli.sh DIR`, {len(ab)} rounds alternated on the same shards, "
                     f"load {ab_load}): wall time ratios {', '.join(f'{r:.2f}' for r in ab)}, "
                     f"median {sorted(ab)[len(ab) // 2]:.2f}.")]
    return "\n".join(out)


def perf_montecarlo_ab():
    """crates/bench/montecarlo.sh with OTHER= the build before the runs'
    lockstep, its output unedited: each round's wall times and ratio."""
    text = open("docs/data/perf-montecarlo.txt", encoding="utf-8").read()
    rounds = re.findall(r"^ROUND (\d+) this ([\d.]+) s other ([\d.]+) s ratio ([\d.]+) \(costs\.csv, summary\.csv, "
                        r"stats\.json, report\.md byte-identical\)$", text, re.M)
    if not rounds:
        sys.exit("docs/data/perf-montecarlo.txt: no ROUND lines (make it with OTHER=, see docs/performance.md)")
    load = re.search(r"^== machine: .*; load ([\d.]+)", text, re.M).group(1)
    other = re.search(r"then OTHER \((.*)\)$", text, re.M).group(1)
    trials = re.search(r"rounds of montecarlo --trials (\d+) --threads (\d+)", text)
    median = statistics.median(float(r[3]) for r in rounds)
    each = "; ".join(f"{float(r[1]):.2f} s against {float(r[2]):.2f} s" for r in rounds)
    return wrap(f"`dualctl montecarlo --trials {trials.group(1)} --threads {trials.group(2)}` against the build "
                f"before, `{other}` (`OTHER={other} bash crates/bench/montecarlo.sh`, {len(rounds)} rounds "
                f"alternated, load {load}): {each}; wall time ratios "
                f"{', '.join(f'{float(r[3]):.2f}' for r in rounds)}, median {median:.2f}. "
                f"In every round `costs.csv`, `summary.csv`, `stats.json` and `report.md` of the two builds "
                f"are byte-identical (the script compares them).")


def perf_rt_max_rate():
    """The highest rate at which no run missed a deadline, per controller."""
    best = {}
    for r in perf_realtime():
        if r["missed"] == 0:
            best[r["kind"]] = max(best.get(r["kind"], 0), r["rate_hz"])
    return best


def perf_summary_table():
    data, meta = perf_tail()
    t = {r["controller"]: r for r in data}
    # The outputs of crates/bench/peer-cpp/run.sh and crates/bench/montecarlo.sh, unedited.
    with open("docs/data/perf-peer-cpp.txt", encoding="utf-8") as f:
        peer_text = f.read()
    peer = json.loads(re.search(r"^RESULT (.*)$", peer_text, re.M).group(1))
    peer["load"] = re.search(r"^== machine: .*; load ([\d.]+)", peer_text, re.M).group(1)
    with open("docs/data/perf-montecarlo.txt", encoding="utf-8") as f:
        mc_text = f.read()
    # The median line of a run with OTHER= (its rounds), else the one run's.
    mc = float((re.search(r"^wall time: median ([\d.]+) s", mc_text, re.M)
                or re.search(r"wall time: ([\d.]+) s", mc_text)).group(1))
    mc_load = re.search(r"^== machine: .*; load ([\d.]+)", mc_text, re.M).group(1)
    _, merge = perf_merge()
    rt = perf_realtime()
    at200 = [r for r in rt if r["rate_hz"] == 200]
    best = perf_rt_max_rate()
    ok = lambda c: "met" if c else "**not met**"  # noqa: E731
    ut = t["UT-DUA"]
    # The output of crates/bench/peer/run.sh, unedited.
    with open("docs/data/perf-filterpy.txt", encoding="utf-8") as f:
        fp_text = f.read()
    fp = json.loads(re.search(r"^RESULT (.*)$", fp_text, re.M).group(1))
    fp_load = re.search(r"^== machine: .*; load ([\d.]+)", fp_text, re.M).group(1)
    fastest = min(("predict", "shortcut"), key=lambda v: fp[v]["us_per_step"])
    pu, pe = peer["ut_dua"], peer["ekf_dua"]
    rounds = lambda p: f"over {p['rounds']} rounds, {p['speedup_min']:.2f}–{p['speedup_max']:.2f}×"  # noqa: E731
    ekf = t["EKF-DUA"]

    def full_step(name, back_to_back_us, tail_row, target_us):
        """The full step in both runs that measure it: back to back in the
        peer run's rounds, and each step timed alone in the tail run."""
        alone = float(tail_row["median_ns"]) / 1000
        return (f"{name} full step, median: back to back (the peer run's rounds) / each step timed alone (the tail run)",
                f"{back_to_back_us:.2f} / {alone:.2f} µs", f"≤ {target_us} µs",
                f"{ok(back_to_back_us <= target_us)} / {ok(alone <= target_us)}",
                "`bash crates/bench/peer-cpp/run.sh` / `cargo bench -p dualctl-bench --bench tail`",
                f"{peer.get('load', '?')} / {meta['load']}")

    rows = [
        full_step("UT-DUA", pu["ours_full_us"], ut, 2.0),
        full_step("EKF-DUA", pe["ours_full_us"], ekf, 0.6),
        ("UT-DUA estimator + law against the C++/Eigen peer (median of the rounds' ratios)",
         f"{pu['speedup']:.2f}× ({pu['ours_us']:.2f} against {pu['peer_us']:.2f} µs; {rounds(pu)})", "≥ 1.2×",
         ok(pu["speedup"] >= 1.2), "`bash crates/bench/peer-cpp/run.sh`", peer.get("load", "?")),
        ("EKF-DUA estimator + law against the peer", f"{pe['speedup']:.2f}× "
         f"({pe['ours_us']:.3f} against {pe['peer_us']:.3f} µs; {rounds(pe)})", "≥ 1.2×",
         ok(pe["speedup"] >= 1.2), "`bash crates/bench/peer-cpp/run.sh`", peer.get("load", "?")),
        (f"UT-DUA estimator + law against filterpy's fastest variant (`{fastest}`)",
         f"{fp[fastest]['ratio']:.0f}× ({fp[fastest]['us_per_step']:.0f} µs a step)", "≥ 300×",
         ok(fp[fastest]["ratio"] >= 300), "`bash crates/bench/peer/run.sh`", fp_load),
        ("UT-DUA step, p99.99 / median", f"{float(ut['p9999_over_median']):.1f}", "≤ 2", ok(float(ut["p9999_over_median"]) <= 2),
         "`cargo bench -p dualctl-bench --bench tail`", meta["load"]),
        ("200 Hz loop through the C ABI, 10 min each law: deadlines missed",
         " and ".join(str(r["missed"]) for r in at200), "0", ok(all(r["missed"] == 0 for r in at200)),
         "`bash crates/bench/realtime/run.sh`", at200[0]["load"]),
        ("highest rate with no miss in its 30 s run (every miss a late wake-up: the hypervisor's)",
         ", ".join(f"{k.upper()} {v:g} Hz" for k, v in sorted(best.items())), "", "", "the same", at200[0]["load"]),
        ("`dualctl merge` of 10⁶ trials", f"{merge['total_s']:.1f} s", "≤ 10 s", ok(merge["total_s"] <= 10),
         "`cargo bench -p dualctl-bench --bench merge_scale`", merge["load"]),
        ("`dualctl montecarlo --trials 500`, wall" + (", the median of the rounds alternated with the build before"
                                                       if "ROUND " in mc_text else ""),
         f"{mc:.2f} s", "≤ 3.0 s", ok(mc <= 3.0),
         "`OTHER=… bash crates/bench/montecarlo.sh`" if "ROUND " in mc_text else "`bash crates/bench/montecarlo.sh`",
         mc_load),
    ]
    out = ["| figure | measured | target | | command | load |", "|---|---|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} | {e} | {f} |" for a, b, c, d, e, f in rows]
    return "\n".join(out)


def check_perf_findings():
    failed = []

    def expect(ok, sentence):
        if not ok:
            failed.append(sentence)

    data, meta = perf_tail()
    adaptive = [r for r in data if r["controller"] not in ("NTNA", "PTNA")]
    expect(all(float(r["data_slowest_over_median"]) < 1.2 for r in adaptive),
           "no step of the recorded runs is slow by itself")
    ut = [r for r in data if r["controller"].startswith("UT-")]
    rate = float(meta["interruptions_per_s"])
    # The share of UT steps an interruption lands in: rate x step time.
    share = rate * float(ut[0]["median_ns"]) * 1e-9
    # A UT step is interrupted about `share` of the time (more than 10⁻⁴),
    # and its p99.99 is more than an interruption (> 2 µs) above the median
    # and over three times its p99: not the step's own spread.
    expect(share > 1e-4 and all(float(r["p9999_ns"]) > float(r["median_ns"]) + 2000
                                and float(r["p9999_ns"]) > 3 * float(r["p99_ns"]) for r in ut),
           "the UT steps' p99.99 is an interrupted step")
    rt = perf_realtime()
    at200 = [r for r in rt if r["rate_hz"] == 200]
    expect(len(at200) == 2 and all(r["missed"] == 0 and r["seconds"] >= 600 for r in at200),
           "no deadline was missed in ten minutes at 200 Hz")
    missed = [r for r in rt if r["missed"] > 0]
    expect(all(r["wake_max_ns"] > 1e9 / r["rate_hz"] for r in missed),
           "in every run that missed a deadline, the longest wake-up alone was longer than the period")
    before, after = perf_merge()
    expect(after["total_s"] < before["total_s"] / 2,
           "less than half the time it took before")
    return failed


sources = {
    "faultbench-blind/faultbench.md rows": lambda: "\n".join(
        line
        for line in table(text("faultbench-blind/faultbench.md"), "| fault | level |").splitlines()
        if line.split("|")[1].strip() in ("fault", "---", "none", "spike", "freeze", "storm")
    ),
    "experiment/report.md": lambda: text("experiment/report.md").rstrip("\n"),
    "experiment findings": experiment_findings,
    "faultbench findings": faultbench_findings,
    "faultbench-baselines/faultbench.md": lambda: table(
        text("faultbench-baselines/faultbench.md"), "| fault | level |"
    ),
    "calibration-oat/pairs.csv": oat_table,
    "calibration-full/pairs.csv": full_table,
    "readings claims": readings_claims,
    "readings findings": readings_findings,
    "compare mechanism": mechanism,
    "when-dual-helps/pairs.csv": when_table,
    # docs/baselines.md, Section IV-B on the realistic plant.
    "experiment-baselines/summary.json": exp_base_table,
    "calibrate fitted": calibrate_fitted,
    "calibrate table-ii": calibrate_table,
    "calibrate claims": calibrate_claims,
    "calibrate goal": calibrate_goal,
    "calibrate pareto": calibrate_pareto,
    "dual-vs-cautious/pairs.csv": dual_vs_cautious_table,
    "probing": probing_table,
    "docs/data/perf-tail.csv": perf_tail_table,
    "docs/data/perf-realtime.txt": perf_realtime_table,
    "docs/data/perf-merge.json": perf_merge_table,
    "docs/data/perf-montecarlo.txt": perf_montecarlo_ab,
    "performance summary": perf_summary_table,
    "section iv-b readings": ivb_table,
    "docs/data/mujoco-baselines.json setup": mujoco_setup,
    "docs/data/mujoco-baselines.csv": mujoco_table,
    "docs/data/mujoco-baselines.csv slip": mujoco_slip,
    "mujoco findings": mujoco_findings,
    "docs/data/mujoco-section4b.csv": mujoco_md_4b,
    "docs/data/mujoco-mc200.csv": mujoco_md_mc,
}


def source(name):
    m = re.fullmatch(r"(.+)/report\.md table-ii", name)
    if m:
        return table_ii(m.group(1))
    m = re.fullmatch(r"(.+)/stats\.json tests", name)
    if m:
        return tests_text(m.group(1))
    if name not in sources:
        sys.exit(f"unknown generated block {name!r}")
    return sources[name]()


def fill(m):
    return f"{m.group(0).splitlines()[0]}\n{source(m.group(1))}\n<!-- end generated -->"


def regenerate(page):
    """`page` (a page's text) with its generated tables filled in."""
    fresh = page
    # The fault-bench table (it starts with its header; no markers).
    unmarked = re.sub(r"<!-- generated:.*?<!-- end generated -->", "", fresh, flags=re.S)
    if "| fault | level |" in unmarked:
        fb = table(text("faultbench/faultbench.md"), "| fault | level |")
        a = fresh.index("| fault | level |")
        while "<!-- generated:" in fresh[max(0, fresh.rfind("\n\n", 0, a)) : a]:
            a = fresh.index("| fault | level |", a + 1)
        b = fresh.index("\n\n", a)
        fresh = fresh[:a] + fb + fresh[b:]
    return re.sub(
        r"^<!-- generated: ([^\n>]+?) \(bash scripts/docs.sh\) -->\n(?:.*?\n)??<!-- end generated -->$",
        fill,
        fresh,
        flags=re.S | re.M,
    )


stale_pages = []
for page in ["README.md", *sorted(glob.glob("docs/*.md"))]:
    with open(page, encoding="utf-8") as f:
        old = f.read()
    fresh = regenerate(old)
    if fresh == old:
        continue
    if check:
        stale_pages.append(page)
        continue
    with open(page + ".tmp", "w", encoding="utf-8") as f:
        f.write(fresh)
    os.replace(page + ".tmp", page)
    print(f"updated the generated tables in {page}")
failed = (check_findings() + check_mujoco_findings() + check_calibrate_findings() + check_dvc_findings() + check_ivb_findings()
          + check_probing_findings() + check_perf_findings())
for sentence in failed:
    print(f"docs: a finding no longer holds on the runs: {sentence!r}", file=sys.stderr)
if stale_pages:
    print(
        f"stale: the generated tables in {', '.join(stale_pages)} (regenerate with: bash scripts/docs.sh)",
        file=sys.stderr,
    )
sys.exit(1 if stale_pages or failed else 0)
