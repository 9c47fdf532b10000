# Sourced by the peers' run.sh (crates/bench/peer, crates/bench/peer-cpp), which set
# `here` to their own folder first: the workspace root, the step count
# (STEPS, default 400), the output folder `$here/out`, and `export_trace`.

root="$(cd "$here/../../.." && pwd)"
steps="${STEPS:-400}"
out="$here/out"
mkdir -p "$out"

# export_trace SCHEME SECONDS TIMING: exports $steps steps of SCHEME's
# closed loop to $out/trace-SCHEME.json and times dualctl on them for
# SECONDS, the timing into $out/TIMING (and on stdout). export_trace is a
# harness-less bench target of dualctl-bench (built in the bench profile,
# i.e. optimised; `cargo test` does not build it).
export_trace() {
    echo "== dualctl: exporting $steps steps of $1 and timing dualctl on them"
    (cd "$root" && cargo bench -q -p dualctl-bench --bench export_trace -- \
        --controller "$1" --steps "$steps" --out "$out/trace-$1.json" --time "$2") \
        | tee "$out/$3"
}
