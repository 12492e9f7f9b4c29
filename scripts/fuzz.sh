#!/usr/bin/env bash
# Runs each cargo-fuzz target for SECONDS (default 300) and prints, per
# target, the executions and the crashes found.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Targets: graph_formation laws arm impedance hitl (all by default), one after
# the other on one core each. FUZZ_SANITIZER=address (or memory, thread…)
# builds with that sanitizer, which needs nightly features: the script then
# sets RUSTC_BOOTSTRAP=1. The default, `none`, works on stable; the library
# forbids unsafe code, so the sanitizers add little beyond libFuzzer's own
# coverage-guided search. Corpora grow in fuzz/corpus/<target>/, crashing
# inputs land in fuzz/artifacts/<target>/ and logs in fuzz/logs/.
# Installs cargo-fuzz if it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

secs=${1:-300}
shift || true
if [ "$#" -gt 0 ]; then
    targets=("$@")
else
    targets=(graph_formation laws arm impedance hitl)
fi
san=${FUZZ_SANITIZER:-none}
if [ "$san" != none ]; then
    export RUSTC_BOOTSTRAP=1
fi

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "installing cargo-fuzz"
    cargo install cargo-fuzz --locked
fi

count() { if [ -d "$1" ]; then find "$1" -type f | wc -l; else echo 0; fi; }

mkdir -p fuzz/logs
failed=0
for t in "${targets[@]}"; do
    log="fuzz/logs/$t.log"
    before=$(count "fuzz/artifacts/$t")
    start=$(date +%s)
    status=0
    cargo fuzz run -s "$san" "$t" -- \
        -max_total_time="$secs" -print_final_stats=1 >"$log" 2>&1 || status=$?
    took=$(( $(date +%s) - start ))
    execs=$(awk '/^stat::number_of_executed_units:/ {print $2}' "$log" | tail -n 1)
    after=$(count "fuzz/artifacts/$t")
    crashes=$(( after - before ))
    printf '%s: %s s (run %s s incl. build), %s executions, %s crashes\n' \
        "$t" "$secs" "$took" "${execs:-?}" "$crashes"
    if [ "$status" -ne 0 ] || [ "$crashes" -gt 0 ]; then
        failed=1
        grep -E 'panicked at|SUMMARY|artifact_prefix|Test unit written' "$log" | head -n 5 || true
    fi
done
exit "$failed"
