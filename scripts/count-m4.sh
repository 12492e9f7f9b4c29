#!/usr/bin/env bash
# Counts the instructions the Cortex-M4F executes in each measured region of
# the firmware image, under QEMU, deterministically; then prints the image's
# footprint and the stack high-water mark of one tick.
#
#   scripts/count-m4.sh          release image (opt-level 3, fat LTO, 1 CGU)
#   OPT=s scripts/count-m4.sh    same at opt-level "s"
#
# Method: QEMU translates one guest instruction per block (`-singlestep`, or
# `-accel tcg,one-insn-per-tb=on` on QEMU >= 8.1) and logs every block it runs
# (`-d exec,nochain`), so the log has one line per executed instruction with
# its PC. A region is what runs between the return of `mark_<name>_begin` and
# the entry of `mark_<name>_end` (addresses from `arm-none-eabi-nm`); the
# `empty` region measures the harness alone (call, black_box traffic), and
# "net" subtracts its mean.
#
# Adding a workload (FK+J per preset, formation law at n agents, impedance
# update, the full HITL tick): one line in `run()` in firmware/src/main.rs,
#     let r = region!(fk_j_anthro, 5, black_box(my_workload(black_box(&input))));
# with a unique name and id (and a check of `r`). This script finds every
# `mark_*_begin`/`mark_*_end` pair by itself; nothing to change here.
set -euo pipefail
. "$(dirname "$0")/firmware-common.sh"
[ -n "${OPT:-}" ] && export CARGO_PROFILE_RELEASE_OPT_LEVEL="$OPT"

ensure_tools
echo "==> build (opt-level ${OPT:-3})"
build_fw

ver="$(qemu-system-arm --version | sed -n 's/.*version \([0-9]*\)\.\([0-9]*\).*/\1 \2/p')"
read -r major minor <<<"$ver"
if [ "$major" -gt 8 ] || { [ "$major" -eq 8 ] && [ "$minor" -ge 1 ]; }; then
    step=(-accel tcg,one-insn-per-tb=on)
else
    step=(-singlestep)
fi

log="$(mktemp "${TMPDIR:-/tmp}/count-m4.XXXXXX")"
out="$(mktemp "${TMPDIR:-/tmp}/count-m4-out.XXXXXX")"
trap 'rm -f "$log" "$out"' EXIT
echo "==> run under QEMU ${major}.${minor} (${step[*]} -d exec,nochain)"
rc=0
run_fw "${step[@]}" -d exec,nochain -D "$log" >"$out" || rc=$?
cat "$out"
[ "$rc" -eq 0 ] || { echo "count-m4: firmware run failed (exit $rc)" >&2; exit 1; }

echo "==> instructions per region (Cortex-M4F, f32)"
arm-none-eabi-nm -S "$ELF" | python3 -c '
import re, sys, collections
log = sys.argv[1]
begin, end = {}, {}
for line in sys.stdin:
    f = line.split()
    if len(f) == 4:
        m = re.fullmatch(r"mark_(\w+)_(begin|end)", f[3])
        if m:
            lo = int(f[0], 16) & ~1
            (begin if m.group(2) == "begin" else end)[m.group(1)] = (lo, lo + int(f[1], 16))
names = sorted(set(begin) & set(end))
in_begin = {}                      # pc -> region, for the begin markers
for n in names:
    lo, hi = begin[n]
    for pc in range(lo, hi, 2):
        in_begin[pc] = n
end_entry = {end[n][0]: n for n in names}
runs = collections.defaultdict(list)
pc_re = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/")
state, cur, count = None, None, 0  # state: None | "begin" | "count"
with open(log) as fh:
    for line in fh:
        m = pc_re.search(line)
        if not m:
            continue
        pc = int(m.group(1), 16)
        if state == "count":
            if end_entry.get(pc) == cur:
                runs[cur].append(count)
                state = None
            else:
                count += 1
        elif state == "begin":
            if in_begin.get(pc) != cur:
                state, count = "count", 1
        if state is None and pc in in_begin:
            state, cur = "begin", in_begin[pc]
base = runs.get("empty")
base = sum(base) / len(base) if base else 0.0
if not names:
    sys.exit("count-m4: no mark_*_begin/mark_*_end pairs in the ELF")
print("%-16s %5s %8s %8s %10s %10s" % ("region", "runs", "min", "max", "mean", "net mean"))
missing = [n for n in names if not runs.get(n)]
for n in names:
    r = runs.get(n, [])
    if not r:
        print("%-16s %5d   (never ran)" % (n, 0)); continue
    mean = sum(r) / len(r)
    net = mean - base if n != "empty" else mean
    print("%-16s %5d %8d %8d %10.1f %10.1f" % (n, len(r), min(r), max(r), mean, net))
print("(net = mean - mean of `empty`, the harness cost of one region)")
if missing:
    sys.exit("count-m4: regions that never ran: " + " ".join(missing))
' "$log"

echo "==> footprint"
footprint
grep -E '^stack_' "$out" | sed 's/^/stack high-water (painting): /'
