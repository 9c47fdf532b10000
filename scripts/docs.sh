#!/usr/bin/env bash
# The README's figures and its fault-bench table, regenerated with the
# built-in defaults by the commands the README names:
#   docs/fig5.png        dualctl compare
#   docs/fig9ab.png      dualctl experiment all  (tracking/fig9ab.png)
#   docs/fig9cd.png      dualctl experiment all  (line-reset/fig9cd.png)
#   docs/faultbench.png  dualctl faultbench      (and the README's table)
# and the generated tables of README.md and docs/*.md (between `<!-- generated: FILE ... -->`
# and `<!-- end generated -->`):
#   Table II             dualctl montecarlo      (montecarlo/report.md; the tests
#                        beside it from its stats.json)
#   Fig. 9's tables      dualctl experiment all --seeds 20 (experiment/report.md)
#   the blind-stop rows  dualctl faultbench --blind-stop 0.5 (its faultbench.md:
#                        the fault-free, spike, freeze and storm rows)
#
#   bash scripts/docs.sh           regenerate them in place
#   bash scripts/docs.sh --check   fail (exit 1) if any is stale (CI runs this)
#
# Rendering is pure Rust with an embedded font and every run is seeded, so
# the files are byte-for-byte reproducible.
set -euo pipefail
cd "$(dirname "$0")/.."
check=0
case "${1:-}" in
  --check) check=1 ;;
  "") ;;
  *) echo "usage: bash scripts/docs.sh [--check]" >&2; exit 2 ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() { cargo run -q -p dualctl -- "$@" > /dev/null; }
run compare --out "$tmp/compare"
run experiment all --seeds 20 --out "$tmp/experiment"
run montecarlo --out "$tmp/montecarlo"
run faultbench --out "$tmp/faultbench"
run faultbench --blind-stop 0.5 --out "$tmp/faultbench-blind"
stale=0
for pair in \
  "compare/fig5.png:docs/fig5.png" \
  "experiment/tracking/fig9ab.png:docs/fig9ab.png" \
  "experiment/line-reset/fig9cd.png:docs/fig9cd.png" \
  "faultbench/faultbench.png:docs/faultbench.png"; do
  new="$tmp/${pair%%:*}"
  doc="${pair##*:}"
  if ! cmp -s "$new" "$doc"; then
    if [ "$check" = 1 ]; then
      echo "stale: $doc (regenerate with: bash scripts/docs.sh)" >&2
      stale=1
    else
      cp "$new" "$doc.tmp" && mv "$doc.tmp" "$doc"
      echo "updated $doc"
    fi
  fi
done
# The tables of README.md and docs/*.md are those the runs wrote: the
# fault-bench table of faultbench.md, Table II of montecarlo/report.md, the
# experiment tables of experiment/report.md.
python3 - "$tmp" "$check" <<'PY' || stale=1
import re, sys
tmp, check = sys.argv[1], sys.argv[2] == "1"

def table(text, head):
    a = text.index(head)
    b = text.find("\n\n", a)
    return text[a : b if b >= 0 else len(text)].rstrip("\n")

# The marked blocks: their sources.
sources = {
    "montecarlo/report.md table-ii": lambda: table(
        open(f"{tmp}/montecarlo/report.md", encoding="utf-8").read(), "| Controller | Median"
    ),
    "faultbench-blind/faultbench.md rows": lambda: "\n".join(
        line
        for line in table(
            open(f"{tmp}/faultbench-blind/faultbench.md", encoding="utf-8").read(), "| fault | level |"
        ).splitlines()
        if line.split("|")[1].strip() in ("fault", "---", "none", "spike", "freeze", "storm")
    ),
    "experiment/report.md": lambda: open(f"{tmp}/experiment/report.md", encoding="utf-8").read().rstrip("\n"),
    "montecarlo/stats.json tests": lambda: tests_text(f"{tmp}/montecarlo/stats.json"),
}
def tests_text(path):
    """The prose beside Table II: its omnibus tests and the Games-Howell
    pairs that are not significant, every number from stats.json."""
    import json, textwrap
    d = json.load(open(path, encoding="utf-8"))
    g = lambda v: f"{v:.4g}"
    lv, we, bf, kw = d["levene"], d["welch"], d["brown_forsythe"], d["kruskal_wallis"]
    worst = max(t["p"] for t in (lv, we, bf, kw))
    exp = int(__import__("math").floor(__import__("math").log10(worst))) + 1
    pairs = d["games_howell"]
    not_sig = [p for p in pairs if p["p"] >= 0.05]
    text = (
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
        text += "; not " + ", ".join(f"{p['a']} vs {p['b']} (p = {p['p']:.3g})" for p in not_sig)
    return "\n".join(textwrap.wrap(text + ".", 78, break_long_words=False, break_on_hyphens=False))

def fill(m):
    name = m.group(1)
    if name not in sources:
        sys.exit(f"README.md: unknown generated block {name!r}")
    return f"{m.group(0).splitlines()[0]}\n{sources[name]()}\n<!-- end generated -->"

def regenerate(readme):
    """`readme` (a page's text) with its generated tables filled in."""
    fresh = readme
    # The fault-bench table (it starts with its header; no markers).
    unmarked = re.sub(r"<!-- generated:.*?<!-- end generated -->", "", fresh, flags=re.S)
    if "| fault | level |" in unmarked:
        fb = table(open(f"{tmp}/faultbench/faultbench.md", encoding="utf-8").read(), "| fault | level |")
        a = fresh.index("| fault | level |")
        while "<!-- generated:" in fresh[max(0, fresh.rfind("\n\n", 0, a)) : a]:
            a = fresh.index("| fault | level |", a + 1)
        b = fresh.index("\n\n", a)
        fresh = fresh[:a] + fb + fresh[b:]
    return re.sub(
        r"^<!-- generated: ([^\n>]+?) \(bash scripts/docs.sh\) -->\n(?:.*?\n)??<!-- end generated -->$",
        fill, fresh, flags=re.S | re.M,
    )

import glob, os
stale_pages = []
for page in ["README.md", *sorted(glob.glob("docs/*.md"))]:
    readme = open(page, encoding="utf-8").read()
    fresh = regenerate(readme)
    if fresh == readme:
        continue
    if check:
        stale_pages.append(page)
        continue
    open(page + ".tmp", "w", encoding="utf-8").write(fresh)
    os.replace(page + ".tmp", page)
    print(f"updated the generated tables in {page}")
if stale_pages:
    print(f"stale: the generated tables in {', '.join(stale_pages)} (regenerate with: bash scripts/docs.sh)", file=sys.stderr)
    sys.exit(1)
PY
exit "$stale"
