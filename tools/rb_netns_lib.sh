# rb_netns_lib.sh: sourced by the scripts that run LCM over UDP (demo, namespace tests).
#   rb_in_netns SCRIPT ARGS...  re-runs SCRIPT inside a private network namespace (tools/netns.sh:
#                               loopback only, multicast on; LCM URLs must carry ttl=0), once
#   rb_netns_enter SCRIPT BUILD sets BUILD (made absolute), re-runs SCRIPT BUILD inside the
#                               namespace (rb_in_netns), then goes to RB_DIR: a script's start-up
#   rb_bin BUILD NAME           the path of a built program (BUILD/ or BUILD/server/app/)
# RB_DIR must be the project root.
rb_in_netns() {
    local script=$1
    shift
    if [ "${RB_NETNS_INSIDE:-}" != 1 ]; then
        RB_NETNS_INSIDE=1 exec "$RB_DIR/tools/netns.sh" bash "$script" "$@"
    fi
}

rb_netns_enter() {
    BUILD=$2
    case $BUILD in /*) ;; *) BUILD=$PWD/$BUILD ;; esac
    rb_in_netns "$1" "$BUILD"
    cd "$RB_DIR"
}

rb_bin() {
    local b
    for b in "$1/$2" "$1/server/app/$2"; do
        [ -x "$b" ] && { echo "$b"; return 0; }
    done
    echo "$(basename "$0"): $2 not found under $1 (build it first)" >&2
    return 1
}

# rb_scratch NAME: a temporary folder TMP and an array pids of background processes, both cleaned
# up at exit (the processes killed, the folder removed); fail MESSAGE prints the tails of the
# TMP/*.err logs and exits 1.
rb_scratch() {
    TMP=$(mktemp -d "/tmp/$1.XXXXXX")
    pids=()
    trap rb_scratch_cleanup EXIT
}

rb_scratch_cleanup() {
    local p
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$TMP"
}

fail() {
    echo "$(basename "$0"): FAIL: $*" >&2
    for f in "$TMP"/*.err; do [ -s "$f" ] && { echo "--- $f" >&2; tail -25 "$f" >&2; }; done
    exit 1
}
