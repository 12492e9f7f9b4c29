#!/usr/bin/env bash
# Builds the Cortex-M4F firmware image (firmware/) and runs it under QEMU
# (mps2-an386); the firmware checks its results and exits with success or
# failure through semihosting, which this script propagates.
#
#   scripts/firmware.sh [run]        build (release: opt-level 3, fat LTO, 1 CGU),
#                                    print the footprint, run under QEMU
#   scripts/firmware.sh panic-never  link with `panic-never` (must link), then
#                                    with `panic-never,deliberate-panic` (must
#                                    FAIL to link): both directions of the check
#   scripts/firmware.sh all          both
#
# OPT=s scripts/firmware.sh run      same at opt-level "s" (flash vs speed)
#
# Installs qemu-system-arm and binutils-arm-none-eabi from Debian (apt-get) and
# the rustup target when missing.
set -euo pipefail
. "$(dirname "$0")/firmware-common.sh"
[ -n "${OPT:-}" ] && export CARGO_PROFILE_RELEASE_OPT_LEVEL="$OPT"

do_run() {
    echo "==> firmware: build (opt-level ${OPT:-3})"
    build_fw
    footprint
    echo "==> firmware: run under qemu-system-arm -machine mps2-an386"
    local rc=0
    run_fw || rc=$?
    case $rc in
        0) echo "firmware: PASS" ;;
        124) echo "firmware: TIMEOUT after ${QEMU_TIMEOUT}s" >&2; return 1 ;;
        *) echo "firmware: FAIL (exit $rc)" >&2; return 1 ;;
    esac
}

do_panic_never() {
    echo "==> panic-never: the image must link with no panic path"
    if ! build_fw --features panic-never; then
        echo "panic-never: FAIL: the firmware has a reachable panic path" >&2
        return 1
    fi
    echo "panic-never: links (no reachable panic)"
    echo "==> panic-never: a deliberate panic path must fail the link"
    local log
    log="$(mktemp)"
    if build_fw --features panic-never,deliberate-panic >"$log" 2>&1; then
        echo "panic-never: FAIL: the deliberate panic path linked; the check is blind" >&2
        rm -f "$log"
        return 1
    fi
    if grep -q "panicking branch" "$log"; then
        echo "panic-never: deliberate panic rejected at link time, as it must be:"
        grep -m1 "panicking branch" "$log" | sed 's/^ */  /'
    else
        echo "panic-never: FAIL: the build failed for another reason:" >&2
        cat "$log" >&2
        rm -f "$log"
        return 1
    fi
    rm -f "$log"
    # Leave the ordinary image built, so a following count/run uses it.
    build_fw
}

ensure_tools
case "${1:-run}" in
    run) do_run ;;
    panic-never) do_panic_never ;;
    all) do_run && do_panic_never ;;
    *) echo "usage: $0 [run|panic-never|all]" >&2; exit 2 ;;
esac
