# rb_netns_lib.sh: sourced by the scripts that run LCM over UDP (demo, namespace tests).
#   rb_in_netns SCRIPT ARGS...  re-runs SCRIPT inside a private network namespace (tools/netns.sh:
#                               loopback only, multicast on; LCM URLs must carry ttl=0), once
#   rb_bin BUILD NAME           the path of a built program (BUILD/ or BUILD/server/app/)
# RB_DIR must be the project root.
rb_in_netns() {
    local script=$1
    shift
    if [ "${RB_NETNS_INSIDE:-}" != 1 ]; then
        RB_NETNS_INSIDE=1 exec "$RB_DIR/tools/netns.sh" bash "$script" "$@"
    fi
}

rb_bin() {
    local b
    for b in "$1/$2" "$1/server/app/$2"; do
        [ -x "$b" ] && { echo "$b"; return 0; }
    done
    echo "$(basename "$0"): $2 not found under $1 (build it first)" >&2
    return 1
}
