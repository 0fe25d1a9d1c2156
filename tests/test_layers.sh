#!/bin/bash
# test_layers.sh: the include walls (tools/check_layers.py, docs/architecture.md).
#  1. the project's tree passes: no include crosses a wall beyond tools/layers_debt.txt, and
#     every debt line still occurs;
#  2. negative controls on a scratch tree: a car file including the engine's private header, an
#     rt file including LCM, a debt line that no longer occurs: each fails with its message.
set -u
SRC=$(cd "$(dirname "$0")/.." && pwd)
CHECK=$SRC/tools/check_layers.py
command -v python3 >/dev/null || { echo "SKIP: python3 not installed"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
python3 "$CHECK" "$SRC" || fail "the project's tree crosses a wall (see above)"
TMP=$(mktemp -d /tmp/rtbush_test_layers.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
mk() { # a minimal tree: the engine's public (include/) and private headers, one message
    rm -rf "$TMP/t"
    mkdir -p "$TMP/t/server/engine/include" "$TMP/t/server/car" "$TMP/t/server/rt" "$TMP/t/tools" \
        "$TMP/t/msgs/rtbush" "$TMP/t/clients"
    echo '/* public */' >"$TMP/t/server/engine/include/rb.h"
    echo '/* private */' >"$TMP/t/server/engine/rb_internal.h"
    echo 'struct vehicle_state_t { int64_t utime; }' >"$TMP/t/msgs/rtbush/vehicle_state_t.lcm"
    printf '#include "rb.h"\n' >"$TMP/t/server/car/car.c"
    : >"$TMP/t/tools/layers_debt.txt"
}
expect_fail() { # expect_fail WHAT MESSAGE
    rc=0; python3 "$CHECK" "$TMP/t" >"$TMP/out" 2>&1 || rc=$?
    [ "$rc" -eq 1 ] || { cat "$TMP/out"; fail "$1: exit $rc, want 1"; }
    grep -q "$2" "$TMP/out" || { cat "$TMP/out"; fail "$1: no '$2'"; }
    echo "ok: $1 is refused"
}
mk
python3 "$CHECK" "$TMP/t" >"$TMP/out" 2>&1 || { cat "$TMP/out"; fail "the clean scratch tree fails"; }
printf '#include "rb_internal.h"\n' >>"$TMP/t/server/car/car.c"
expect_fail "car including the engine's private header" \
    "server/car/car.c:2: includes server/engine/rb_internal.h (private to engine)"
mk
printf '#include <lcm/lcm.h>\n' >"$TMP/t/server/rt/tick.c"
expect_fail "rt including LCM" "server/rt/tick.c:1: includes <lcm/lcm.h> (rt knows no bus)"
mk
printf '#include "rtbush_vehicle_state_t.h"\n' >"$TMP/t/server/car/out.c"
expect_fail "car including a message type" "car may not use msgs"
mk
echo '/* stray */' >"$TMP/t/server/engine/rb_stray.h"
expect_fail "an engine header outside include/ not listed as private" \
    "server/engine/rb_stray.h: a header of engine outside server/engine/include/, not listed in PRIVATE"
mk
echo '/* moved */' >"$TMP/t/server/engine/include/rb_internal.h"
rm "$TMP/t/server/engine/rb_internal.h"
expect_fail "a private header in the public folder" \
    "server/engine/include/rb_internal.h: private (PRIVATE lists server/engine/rb_internal.h), but in the public folder"
mk
echo "server/car/car.c -> server/engine/rb_internal.h" >"$TMP/t/tools/layers_debt.txt"
expect_fail "a stale debt line" "no longer occurs"
echo "test_layers.sh: ok"
