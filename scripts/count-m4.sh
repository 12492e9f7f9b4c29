#!/usr/bin/env bash
# Counts the instructions the Cortex-M4F executes in each measured region of
# the firmware image, under QEMU, deterministically; then prints the image's
# footprint and the stack high-water mark of one tick.
#
#   scripts/count-m4.sh          release image (opt-level 3, fat LTO, 1 CGU)
#   OPT=s scripts/count-m4.sh    same at opt-level "s"
#   PROFILE=tick scripts/count-m4.sh
#                                also: instructions of the first run of that
#                                region by function (which code costs what)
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

if [ -n "${PROFILE:-}" ]; then
    echo "==> region ${PROFILE}: instructions by function (first run)"
    arm-none-eabi-nm -S -C "$ELF" | python3 -c '
import re, sys, bisect, collections
log, region = sys.argv[1], sys.argv[2]
syms = []
for line in sys.stdin:
    f = line.split(None, 3)
    if len(f) == 4 and f[2] in "tTwW":
        syms.append((int(f[0], 16) & ~1, int(f[1], 16), f[3].strip()))
syms.sort()
starts = [a for a, _, _ in syms]
def name(pc):
    i = bisect.bisect_right(starts, pc) - 1
    return syms[i][2] if i >= 0 and pc < syms[i][0] + syms[i][1] else "?"
marks = {n: (a, a + z) for a, z, n in syms if n.startswith("mark_")}
if "mark_%s_begin" % region not in marks:
    sys.exit("count-m4: no region " + region)
b, e = marks["mark_%s_begin" % region], marks["mark_%s_end" % region][0]
pc_re = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/")
state, cnt = None, collections.Counter()
with open(log) as fh:
    for line in fh:
        m = pc_re.search(line)
        if not m:
            continue
        pc = int(m.group(1), 16)
        if state == "count":
            if pc == e:
                break
            cnt[name(pc)] += 1
        elif state == "begin":
            if not b[0] <= pc < b[1]:
                state = "count"
                cnt[name(pc)] += 1
        elif b[0] <= pc < b[1]:
            state = "begin"
print("%7d  total" % sum(cnt.values()))
for n, k in cnt.most_common():
    print("%7d  %s" % (k, n))
' "$log" "$PROFILE"
fi

echo "==> footprint"
footprint
grep -E '^stack_' "$out" | sed 's/^/stack high-water (painting): /'

echo "==> footprint of the f32 control path alone (features f32-only: no f64 reference checks)"
build_fw --features f32-only
footprint_brief
library_share
control_path_share
build_fw
