#!/usr/bin/env bash
# The README's figures and its fault-bench table, regenerated with the
# built-in defaults by the commands the README names:
#   docs/fig5.png        dualctl compare
#   docs/fig9ab.png      dualctl experiment all  (tracking/fig9ab.png)
#   docs/fig9cd.png      dualctl experiment all  (line-reset/fig9cd.png)
#   docs/faultbench.png  dualctl faultbench      (and the README's table)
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
run experiment all --out "$tmp/experiment"
run faultbench --out "$tmp/faultbench"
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
# The fault-bench table of the README is the one faultbench.md holds.
table() { sed -n '/^| fault | level |/,/^$/p' "$1" | sed '/^$/d'; }
if [ "$(table "$tmp/faultbench/faultbench.md")" != "$(table README.md)" ]; then
  if [ "$check" = 1 ]; then
    echo "stale: the fault-bench table in README.md (regenerate with: bash scripts/docs.sh)" >&2
    stale=1
  else
    python3 - "$tmp/faultbench/faultbench.md" <<'PY'
import sys
new = open(sys.argv[1]).read()
new = new[new.index("| fault | level |"):]
new = new[: new.index("\n\n")]
readme = open("README.md").read()
a = readme.index("| fault | level |")
b = readme.index("\n\n", a)
open("README.md.tmp", "w").write(readme[:a] + new + readme[b:])
PY
    mv README.md.tmp README.md
    echo "updated the fault-bench table in README.md"
  fi
fi
exit "$stale"
