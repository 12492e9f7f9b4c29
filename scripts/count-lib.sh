#!/usr/bin/env bash
# Host instruction counts (issue 7, host half): every workload of
# examples/count_lib.rs under callgrind, counting only the calls inside its
# `count_lib::measure` marker. Prints instructions per call and per unit
# (edge for formation laws). Deterministic: same binary, same counts.
#
#   scripts/count-lib.sh                  # all workloads
#   scripts/count-lib.sh 'law9f/*'        # workloads matching a glob
#   ANNOTATE=1 scripts/count-lib.sh fkj/elbow/f64   # plus callgrind_annotate
#   CARGO_TARGET_DIR=target/v3 RUSTFLAGS='-C target-cpu=x86-64-v3' \
#       scripts/count-lib.sh                      # AVX2 + FMA build (not the default)
#
# Needs valgrind (installed from Debian packages if missing and run as root).
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v valgrind >/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq valgrind >/dev/null
    else
        echo "count-lib: valgrind not found (apt-get install valgrind)" >&2
        exit 1
    fi
fi

cargo build --release --example count_lib --quiet
bin=${CARGO_TARGET_DIR:-target}/release/examples/count_lib
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

pattern=${1:-*}
printf '%-22s %8s %14s %12s %10s\n' workload iters instructions "per call" "per unit"
for w in $("$bin" --list); do
    # shellcheck disable=SC2053 # glob match intended
    [[ $w == $pattern ]] || continue
    file="$out/cg.${w//\//_}"
    line=$(valgrind --tool=callgrind --callgrind-out-file="$file" \
        --toggle-collect='count_lib::measure*' "$bin" "$w" 2>"$file.log") || {
        cat "$file.log" >&2
        exit 1
    }
    read -r _ iters units unit <<<"$line"
    total=$(awk '/^totals:/ {print $2}' "$file")
    awk -v w="$w" -v i="$iters" -v t="$total" -v n="$units" -v u="$unit" 'BEGIN {
        pc = t / i
        if (u == "call") printf "%-22s %8d %14d %12.1f %10s\n", w, i, t, pc, "-"
        else printf "%-22s %8d %14d %12.1f %7.2f/%s\n", w, i, t, pc, pc / n, u
    }'
    if [ -n "${ANNOTATE:-}" ]; then
        callgrind_annotate --auto=no "$file" | sed -n '/file:function/,/^$/p' | head -25
        callgrind_annotate --auto=yes "$file" >"$out/annotate.${w//\//_}.txt" 2>/dev/null || true
    fi
done
echo "(harness = loop + input load + black_box of an FK+J-sized result; subtract it from per-call FK+J figures)"
