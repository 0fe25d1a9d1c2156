#!/bin/bash
# test_engine_state.sh: the engine keeps no state of its own (issue 19, item 5; STYLE.md 1).
# Everything that changes lives in rb_data; the model is read-only after rb_model_compile.
#  1. server/engine (its sources, private headers and include/) has no thread-local storage and no mutable file-scope variable (a `static`
#     or global at column 0 that is neither const nor a function), and no cast to a non-const
#     pointer of a model type (the way a write through a const rb_model * would come back);
#  2. negative controls on a scratch copy: each of the three kinds, injected, is refused.
set -u
SRC=$(cd "$(dirname "$0")/.." && pwd)
fail() { echo "FAIL: $*"; exit 1; }
# check DIR: prints the offending lines and returns 1 when DIR has any
check() {
    local bad=0 f
    if grep -nE '\b(_Thread_local|thread_local|__thread)\b' "$1"/*.[ch] "$1"/include/*.h; then
        echo "  ^ thread-local storage in the engine"; bad=1
    fi
    # a file-scope definition at column 0: static or a plain type, not const, not a function
    # (no parenthesis on the line), not a declaration of a type or an extern
    for f in "$1"/*.[ch] "$1"/include/*.h; do
        if grep -nE '^(static +)?(unsigned +|signed +|long +|short +)*(int|long|double|float|char|size_t|[a-z_]+_t|rb_[a-z_]+) +\**[A-Za-z_][A-Za-z_0-9]*( *\[[^]]*\])* *(=.*)?;' "$f" |
            grep -vE '\(|^[0-9]+: *(typedef|extern|struct|enum|return)\b|\bconst\b' | sed "s|^|$f:|" | grep .; then
            echo "  ^ mutable file-scope state in the engine"; bad=1
        fi
    done
    if grep -nE '\( *(struct +)?rb_(model|kkt_plan|body|joint|force|law|road|tire_params) *\* *\)' "$1"/*.[ch] "$1"/include/*.h; then
        echo "  ^ a cast to a non-const model pointer in the engine"; bad=1
    fi
    return $bad
}
check "$SRC/server/engine" || fail "server/engine keeps state of its own (see above)"
echo "ok: server/engine has no thread-local, no mutable file-scope state, no cast to a model pointer"

TMP=$(mktemp -d /tmp/rtbush_test_engine_state.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
inject() { # inject WHAT LINE: a copy of the engine with LINE appended to law.c must be refused
    rm -rf "$TMP/e" && cp -r "$SRC/server/engine" "$TMP/e"
    printf '%s\n' "$2" >>"$TMP/e/law.c"
    check "$TMP/e" >"$TMP/out" 2>&1 && { cat "$TMP/out"; fail "$1 was not refused"; }
    echo "ok: $1 is refused"
}
inject "a _Thread_local flag" 'static _Thread_local int engaged;'
inject "a static counter" 'static long calls = 0;'
inject "a global table" 'double rb_law_scale[4];'
inject "a write through a const model" 'static void f(const rb_model *m) { ((rb_model *)m)->nx = 0; }'
