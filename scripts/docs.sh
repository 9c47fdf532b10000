#!/usr/bin/env bash
# The README's figures and its fault-bench table, regenerated with the
# built-in defaults by the commands the README names:
#   docs/fig5.png        dualctl compare
#   docs/fig9ab.png      dualctl experiment all  (tracking/fig9ab.png)
#   docs/fig9cd.png      dualctl experiment all  (line-reset/fig9cd.png)
#   docs/faultbench.png  dualctl faultbench      (and the README's table)
#   docs/baselines-period.png  dualctl study examples/studies/when-dual-helps.toml
#   docs/probing.png     dualctl probing         (and docs/calibrate.md's probing table)
# and the generated tables of README.md and docs/*.md (between `<!-- generated: FILE ... -->`
# and `<!-- end generated -->`):
#   Table II             dualctl montecarlo      (montecarlo/report.md; the tests
#                        beside it from its stats.json)
#   Fig. 9's tables      dualctl experiment all --seeds 20 (experiment/report.md)
#   the blind-stop rows  dualctl faultbench --blind-stop 0.5 (its faultbench.md:
#                        the fault-free, spike, freeze and storm rows)
#   docs/results.md      the calibration studies (examples/studies/), the two
#                        readings on seeds 0 and 1 (readings.toml), compare on
#                        seeds 1-3 in both readings, experiment --safety robust
#   docs/baselines.md    the baselines study (examples/studies/when-dual-helps.toml)
#                        and experiment all --seeds 20 --controllers pi,ce-rls
#   On MuJoCo (docs/baselines.md) and docs/mujoco.md's two tables: their MuJoCo
#                        numbers from the committed docs/data/mujoco-*.csv/json,
#                        written outside CI by scripts/mujoco-docs.py (MuJoCo
#                        runs take about 20 minutes each); checked, not rerun
#   docs/performance.md and the README's performance table: from the committed
#                        docs/data/perf-*, written outside CI by the benchmarks
#                        (they need a quiet, pinned core); checked, not rerun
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
# A run's progress goes to stderr; it is shown only if the run fails.
run() { cargo run -q -p dualctl -- "$@" > /dev/null 2> "$tmp/stderr" || { cat "$tmp/stderr" >&2; return 1; }; }
run compare --out "$tmp/compare"
run experiment all --seeds 20 --out "$tmp/experiment"
run montecarlo --out "$tmp/montecarlo"
run faultbench --out "$tmp/faultbench"
run faultbench --blind-stop 0.5 --out "$tmp/faultbench-blind"
run faultbench --controllers ekf-dua,ut-dua,pi,ce-rls --out "$tmp/faultbench-baselines"
# docs/results.md: the calibration studies, the two readings on two seeds,
# Section IV-B with the robust safety layers, and the mechanism's runs.
run experiment all --seeds 20 --safety robust --out "$tmp/experiment-robust"
# docs/baselines.md: Section IV-B with the baselines beside the tests' own.
run experiment all --seeds 20 --controllers pi,ce-rls --out "$tmp/experiment-baselines"
run study examples/studies/calibration-oat.toml --out "$tmp/calibration-oat"
run study examples/studies/calibration-full.toml --out "$tmp/calibration-full"
run study examples/studies/readings.toml --out "$tmp/readings-0"
sed 's/^seed = 0$/seed = 1/' examples/studies/readings.toml > "$tmp/readings-seed-1.toml"
grep -q '^seed = 1$' "$tmp/readings-seed-1.toml"
run study "$tmp/readings-seed-1.toml" --out "$tmp/readings-1"
run study examples/studies/when-dual-helps.toml --out "$tmp/when-dual-helps"
# docs/calibrate.md: Section IV-B's open parts, one at a time (20 seeds each).
for spec in "default:" "v05:--v-max 0.5" "v1:--v-max 1.0" "no-error:--initial-error 0,0,0" \
            "lag10:--lag-ms 10" "x1:--encoder-mode x1" "command:--applied-torque command" "ideal:--ideal"; do
  # shellcheck disable=SC2086 # the flags of a reading, split into words
  run experiment tracking --seeds 20 ${spec#*:} --out "$tmp/ivb-${spec%%:*}"
done
run experiment line-reset --seeds 20 --out "$tmp/ivb-line"
run experiment line-reset --seeds 20 --reset-variance 0.1 --out "$tmp/ivb-line-var01"
# docs/calibrate.md: EKF's dual mode against its cautious mode (Q3 sweep).
run study examples/studies/dual-vs-cautious.toml --out "$tmp/dual-vs-cautious"
# docs/calibrate.md: how much each scheme probes, in both readings.
run probing --out "$tmp/probing-rest"
run probing --scenario examples/scenarios/paper-calibrated.toml --out "$tmp/probing-speed"
# docs/calibrate.md: each committed fitted reading's confirmation, rerun
# with today's code (scripts/calibrate-docs.sh runs the fits themselves).
for r in rest at-speed output-noise; do
  run montecarlo --scenario "examples/scenarios/paper-fitted-$r.toml" --seed 1 --out "$tmp/fitted-$r"
done
for s in 1 2 3; do
  run compare --seed "$s" --out "$tmp/compare-rest-$s"
  run compare --seed "$s" --scenario examples/scenarios/paper-calibrated.toml --out "$tmp/compare-speed-$s"
done
stale=0
for pair in \
  "compare/fig5.png:docs/fig5.png" \
  "experiment/tracking/fig9ab.png:docs/fig9ab.png" \
  "experiment/line-reset/fig9cd.png:docs/fig9cd.png" \
  "faultbench/faultbench.png:docs/faultbench.png" \
  "probing-rest/probing.png:docs/probing.png" \
  "when-dual-helps/study-controller-period.png:docs/baselines-period.png"; do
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
# The generated blocks of README.md and docs/*.md are filled from the
# runs' files, and the findings docs/results.md states in words are tested on them
# (scripts/docs-tables.py says which block reads which file).
python3 scripts/docs-tables.py "$tmp" "$check" || stale=1
exit "$stale"
