#!/usr/bin/env bash
# Instructions per call of each host workload (x86_64, release profile),
# counted by valgrind's callgrind: repeatable, unlike wall-clock time on a
# shared machine.
#
#   scripts/count-host.sh [N] [NAME...]   N calls per workload (default 1000);
#                                         all workloads unless NAMEs are given
#
# Method: examples/count_host.rs runs a workload N times, each call inside an
# `#[inline(never)]` function `count_host::region_<name>`; callgrind runs with
# `--toggle-collect=count_host::region_<name>`, so it counts only the
# instructions inside that function (and what it calls), and the script
# divides the collected total by N. `empty` is the harness alone (call,
# black_box traffic); "net" subtracts it.
#
# Adding a workload (FK+J per preset, formation law at n agents, impedance
# update, the full HITL tick): one `region_<name>` function and one line in
# `REGIONS` in examples/count_host.rs (shared workloads go in
# the hitl-workloads crate, which the firmware counts too). This script
# picks it up from `count_host list`.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || {
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq valgrind >/dev/null
}
N="${1:-1000}"
shift || true
cargo build --release --quiet --example count_host
BIN=target/release/examples/count_host
if [ $# -gt 0 ]; then names=("$@"); else mapfile -t names < <("$BIN" list); fi
# `empty` first, for the net column.
[[ " ${names[*]} " == *" empty "* ]] || names=(empty "${names[@]}")

out="$(mktemp)"
trap 'rm -f "$out"' EXIT
base=""
printf '%-20s %12s %10s %10s\n' workload "instr total" "per call" "net"
for name in "${names[@]}"; do
    valgrind --tool=callgrind --callgrind-out-file="$out" \
        --toggle-collect="count_host::region_${name}" \
        "$BIN" "$N" "$name" 2>"$out.log" >/dev/null
    total="$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out.log")"
    rm -f "$out.log"
    [ -n "$total" ] || { echo "count-host: no count for $name" >&2; exit 1; }
    [ "$total" -gt 0 ] || { echo "count-host: zero count for $name (unknown name?)" >&2; exit 1; }
    per="$(python3 -c "print('%.1f' % ($total / $N))")"
    [ "$name" = empty ] && base="$per"
    net="$(python3 -c "print('%.1f' % ($per - ${base:-0}))")"
    printf '%-20s %12d %10s %10s\n' "$name" "$total" "$per" "$net"
done
echo "(x86_64 host, release; net = per call - per call of \`empty\`)"
