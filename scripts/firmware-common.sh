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
    if len(f) == 4 and "workloads::" in f[3]:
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
    elif name.startswith("hitl_firmware::workloads::"):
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
# branches, through every callee) from the f32 tick and from the setup,
# which builds and primes the loop: the footprint of the control path and of
# construction, whatever LTO chose to inline where.
control_path_share() {
    arm-none-eabi-objdump -d -C --no-show-raw-insn "$ELF" | python3 -c '
import re, subprocess, sys, collections
elf = sys.argv[1]
size = {}
for line in subprocess.run(["arm-none-eabi-nm", "-S", "-C", elf], capture_output=True, text=True).stdout.splitlines():
    f = line.split(None, 3)
    if len(f) == 4 and f[2] in "tTwW":
        size[f[3].strip()] = int(f[1], 16)
calls = collections.defaultdict(set)
cur = None
head = re.compile(r"^[0-9a-f]+ <(.*)>:$")
# Register-indirect calls (`blx rN`) would hide callees from the closure:
# they are counted and must be absent from the reached code.
indirect = collections.Counter()
ind = re.compile(r"\sblx\s+r\d+")
br = re.compile(r"\s(?:bl|blx|b|b\.w|b\.n|b[a-z][a-z]\.w|b[a-z][a-z]\.n|b[a-z][a-z])\s+[0-9a-f]+ <(.*)>\s*$")
for line in sys.stdin:
    m = head.match(line)
    if m:
        cur = m.group(1)
        continue
    if cur and ind.search(line):
        indirect[cur] += 1
    m = br.search(line)
    if m and cur:
        target = re.sub(r"\+0x[0-9a-f]+$", "", m.group(1))
        if target != cur:
            calls[cur].add(target)
def closure(root):
    seen, todo = set(), [root]
    while todo:
        f = todo.pop()
        if f in seen or f not in size:
            continue
        seen.add(f)
        todo.extend(calls[f])
    return seen
def builtin(n):
    return n.startswith("compiler_builtins") or re.match(r"(__aeabi|__.*[sd]f.*|mem(cpy|set|move|cmp))", n)
roots = {"tick": "hitl_firmware::workloads::tick_into::<f32>", "setup": "hitl_firmware::workloads::setup::<f32>"}
missing = [r for r in roots.values() if r not in size]
if missing:
    sys.exit("control_path_share: root symbol not in the image: " + ", ".join(missing))
tick, setup = closure(roots["tick"]), closure(roots["setup"])
def total(s, keep):
    return sum(size[f] for f in s if keep(f))
t = total(tick, lambda f: not builtin(f))
c = total(setup - tick, lambda f: not builtin(f))
b = total(tick | setup, builtin)
hidden = sorted(f for f in tick | setup if indirect[f])
if hidden:
    sys.exit("control_path_share: register-indirect calls in reached code: " + ", ".join(hidden))
print("control path (reachable from Hitl::tick_into, f32): %d bytes (%.1f KiB)" % (t, t / 1024))
print("construction and priming (reachable from workloads::setup, not the tick): %d bytes (%.1f KiB)" % (c, c / 1024))
print("compiler-builtins reachable from either: %d bytes" % b)
if len(sys.argv) > 2:
    for f in sorted(tick, key=lambda f: -size[f]):
        print("  %6d  %s" % (size[f], f[:110]))
' "$ELF" ${CONTROL_PATH_LIST:+list}
}
