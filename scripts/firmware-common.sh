# Shared by scripts/firmware.sh and scripts/count-m4.sh (sourced, not run).
# Installs what the firmware needs from Debian and rustup, builds the image,
# runs it under QEMU and prints its footprint.

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FW="$ROOT/firmware"
TARGET=thumbv7em-none-eabihf
ELF="$FW/target/$TARGET/release/hitl-firmware"
QEMU_TIMEOUT="${QEMU_TIMEOUT:-60}"

# apt-get install the Debian packages that provide the given commands, if missing.
need_debian() { # need_debian CMD PACKAGE [CMD PACKAGE ...]
    local missing=()
    while [ $# -ge 2 ]; do
        command -v "$1" >/dev/null 2>&1 || missing+=("$2")
        shift 2
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "installing from Debian: ${missing[*]}" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

ensure_tools() {
    need_debian qemu-system-arm qemu-system-arm \
        arm-none-eabi-nm binutils-arm-none-eabi
    rustup target list --installed | grep -qx "$TARGET" || rustup target add "$TARGET"
}

# build_fw [cargo args...]: release build of the firmware image.
build_fw() {
    (cd "$FW" && cargo build --release --quiet "$@")
}

# run_fw [qemu args...]: runs $ELF under QEMU; the exit code is the firmware's
# semihosting exit (0 success, 1 failure), 124 on timeout.
run_fw() {
    timeout "$QEMU_TIMEOUT" qemu-system-arm -machine mps2-an386 -cpu cortex-m4 \
        -nographic -monitor none -serial none \
        -semihosting-config enable=on,target=native "$@" -kernel "$ELF" </dev/null
}

# footprint: flash and static RAM of $ELF, and the code by crate.
footprint() {
    local text rodata data bss vt
    read -r vt text rodata data bss < <(arm-none-eabi-size -A "$ELF" | awk '
        $1==".vector_table"{v=$2} $1==".text"{t=$2} $1==".rodata"{r=$2}
        $1==".data"{d=$2} $1==".bss"{b=$2} END{print v+0, t+0, r+0, d+0, b+0}')
    echo "flash: .vector_table $vt + .text $text + .rodata $rodata = $((vt + text + rodata)) bytes"
    echo "static RAM: .data $data + .bss $bss = $((data + bss)) bytes"
    echo "workload functions (flash, bytes):"
    arm-none-eabi-nm -S -C --size-sort "$ELF" | python3 -c '
import sys
for line in sys.stdin:
    f = line.split(None, 3)
    if len(f) == 4 and "hitl_workloads::" in f[3]:
        print("  %6d  %s" % (int(f[1], 16), f[3].strip()))
'
    echo "code by crate (symbol sizes; LTO inlines library code into its callers, so"
    echo "  hitl_firmware includes the library code inlined into the workloads):"
    arm-none-eabi-nm -S -C "$ELF" | python3 -c '
import sys, collections
size = collections.Counter()
for line in sys.stdin:
    f = line.split(None, 3)
    if len(f) < 4 or f[2] not in "tTwW":
        continue
    name = f[3].strip().lstrip("<")
    crate = name.split("::")[0] if "::" in name else "(unmangled: cortex-m-rt, compiler-builtins, markers)"
    size[crate] += int(f[1], 16)
for crate, n in size.most_common():
    print("  %6d  %s" % (n, crate))
'
}

# footprint_brief: flash and static RAM of $ELF.
footprint_brief() {
    arm-none-eabi-size -A "$ELF" | awk '
        $1==".vector_table"{v=$2} $1==".text"{t=$2} $1==".rodata"{r=$2}
        $1==".data"{d=$2} $1==".bss"{b=$2}
        END{printf "flash: .vector_table %d + .text %d + .rodata %d = %d bytes\n", v, t, r, v+t+r;
            printf "static RAM: .data %d + .bss %d = %d bytes\n", d, b, d+b}'
}

# library_share: the code of $ELF that the library brings, by symbol sizes:
# hitl_formation and its dependencies (nalgebra, heapless, libm, ...), the
# workloads (thin wrappers into which LTO inlines library code), and the
# compiler-builtins helpers (memcpy/memset, soft f64); the rest is the
# harness (cortex-m-rt, semihosting output, the checks in main.rs).
library_share() {
    arm-none-eabi-nm -S -C "$ELF" | python3 -c '
import re, sys, collections
lib = ("hitl_formation", "nalgebra", "heapless", "libm", "simba", "num_traits")
size = collections.Counter()
for line in sys.stdin:
    f = line.split(None, 3)
    if len(f) < 4 or f[2] not in "tTwWrR":
        continue
    name = f[3].strip()
    crate = re.sub(r"^[<&\s]+", "", name).split("::")[0].split(" ")[0]
    n = int(f[1], 16)
    if crate in lib:
        size["library (" + crate + ")"] += n
    elif name.startswith("hitl_workloads::"):
        size["library (inlined into workloads::)"] += n
    elif crate == "compiler_builtins" or re.match(r"(__aeabi|__.*[sd]f.*|mem(cpy|set|move|cmp))", name):
        size["compiler-builtins (mem*, soft-float helpers)"] += n
    else:
        size["harness (rt, semihosting, main.rs checks)"] += n
libtotal = sum(v for k, v in size.items() if k.startswith("library"))
for k, v in sorted(size.items(), key=lambda kv: -kv[1]):
    print("  %6d  %s" % (v, k))
print("library code in the image: %d bytes (%.1f KiB; + compiler-builtins %d)" % (
    libtotal, libtotal / 1024, size["compiler-builtins (mem*, soft-float helpers)"]))
'
}

# control_path_share: code bytes of $ELF reachable (by direct calls and
# branches, through every callee) from the f32 tick and from
# `workloads::build`, which constructs the loop as a firmware would at
# start-up (not the priming in `setup`, the harness's own test drive): the
# footprint of the control path and of construction, whatever LTO chose to
# inline where.
#
# Functions are the sized code symbols of `nm -S`, keyed by address. An
# instruction belongs to the function whose [address, address + size) holds
# it, and a branch goes to the function whose range holds its target
# address: objdump's own labels are not trusted, because it also decodes the
# bytes between functions (alignment padding) and, without a mapping symbol,
# data, and names what it finds there after the preceding symbol (a stray
# `bmi.n <f+0x19e>` in the padding after a 74-byte function would otherwise
# pull `f` and its callees into the closure). Decoded bytes outside every
# sized symbol, and the data words of literal pools (`.word`, `.short`), are
# never scanned for branches. Fails when the roots are missing, or when
# reached code calls through a register (`blx rN`) or branches to an address
# outside every sized symbol: either would hide code from the count.
control_path_share() {
    arm-none-eabi-objdump -d --no-show-raw-insn "$ELF" | python3 -c '
import bisect, re, subprocess, sys, collections
elf = sys.argv[1]
def nm(*args):
    out = subprocess.run(["arm-none-eabi-nm", "-S", *args, elf], capture_output=True, text=True, check=True)
    rows = []
    for line in out.stdout.splitlines():
        f = line.split(None, 3)
        if len(f) == 4 and f[2] in "tTwW":
            rows.append((int(f[0], 16) & ~1, int(f[1], 16), f[3].strip()))
    return rows
# Same symbol table, mangled (unique) and demangled (for the report): nm
# lists both in the same order.
raw, shown = nm(), nm("-C")
assert [(a, z) for a, z, _ in raw] == [(a, z) for a, z, _ in shown]
funcs = {}                                   # start -> (size, name)
for (a, z, _), (_, _, n) in zip(raw, shown):
    if z > 0 and (a not in funcs or z > funcs[a][0]):
        funcs[a] = (z, n)
starts = sorted(funcs)
def owner(addr):
    i = bisect.bisect_right(starts, addr) - 1
    if i >= 0 and addr < starts[i] + funcs[starts[i]][0]:
        return starts[i]
    return None
calls = collections.defaultdict(set)
# Register-indirect calls (`blx rN`) would hide callees from the closure:
# they are counted and must be absent from the reached code.
indirect = collections.Counter()
# Likewise a branch from reached code to an address no sized symbol holds.
stray = collections.Counter()
insn = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
ind = re.compile(r"^blx$")
branch = re.compile(r"^(?:bl|blx|b|b\.w|b\.n|b[a-z][a-z]\.w|b[a-z][a-z]\.n|b[a-z][a-z])$")
target = re.compile(r"^([0-9a-f]+)\s+<")
for line in sys.stdin:
    m = insn.match(line)
    if not m:
        continue
    cur = owner(int(m.group(1), 16))
    if cur is None:
        continue                             # padding or other unowned bytes
    op, args = m.group(2), m.group(3)
    if ind.match(op) and re.match(r"r\d+\b", args):
        indirect[cur] += 1
        continue
    if branch.match(op):
        t = target.match(args)
        if t:
            callee = owner(int(t.group(1), 16))
            if callee is None:
                stray[cur] += 1              # into no sized symbol: unmeasured code
            elif callee != cur:
                calls[cur].add(callee)
def closure(root):
    seen, todo = set(), [root]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(calls[f])
    return seen
def builtin(a):
    n = funcs[a][1]
    return n.startswith("compiler_builtins") or re.match(r"(__aeabi|__.*[sd]f.*|mem(cpy|set|move|cmp))", n)
roots = {"tick": "hitl_workloads::measured::tick_into::<f32>", "build": "hitl_workloads::measured::build::<f32>"}
by_name = {n: a for a, (_, n) in funcs.items()}
missing = [r for r in roots.values() if r not in by_name]
if missing:
    sys.exit("control_path_share: root symbol not in the image: " + ", ".join(missing))
tick, build = closure(by_name[roots["tick"]]), closure(by_name[roots["build"]])
def total(s, keep):
    return sum(funcs[f][0] for f in s if keep(f))
t = total(tick, lambda f: not builtin(f))
c = total(build - tick, lambda f: not builtin(f))
b = total(tick | build, builtin)
hidden = sorted(funcs[f][1] for f in tick | build if indirect[f])
if hidden:
    sys.exit("control_path_share: register-indirect calls in reached code: " + ", ".join(hidden))
lost = sorted(funcs[f][1] for f in tick | build if stray[f])
if lost:
    sys.exit("control_path_share: branches out of every sized symbol in reached code: " + ", ".join(lost))
print("control path (reachable from Hitl::tick_into, f32): %d bytes (%.1f KiB)" % (t, t / 1024))
print("construction (reachable from workloads::build, not the tick): %d bytes (%.1f KiB)" % (c, c / 1024))
print("control path + construction: %d bytes (%.1f KiB)" % (t + c, (t + c) / 1024))
print("compiler-builtins reachable from either: %d bytes" % b)
if len(sys.argv) > 2:
    print("tick closure by function:")
    for f in sorted(tick, key=lambda f: -funcs[f][0]):
        print("  %6d  %s" % (funcs[f][0], funcs[f][1][:110]))
    print("construction (build, not the tick) by function:")
    for f in sorted(build - tick, key=lambda f: -funcs[f][0]):
        print("  %6d  %s" % (funcs[f][0], funcs[f][1][:110]))
' "$ELF" ${CONTROL_PATH_LIST:+list}
}
