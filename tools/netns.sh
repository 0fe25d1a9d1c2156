#!/usr/bin/env bash
# netns.sh CMD [ARG...]: run CMD in a private network namespace whose only interface is loopback,
# up and with multicast routed to it, so that LCM udpm traffic never leaves the namespace. Tests,
# the demo and the benchmark run every LCM exchange over udpm through this.
#
# Every LCM URL used inside must carry ttl=0, e.g. udpm://239.255.76.67:7667?ttl=0: the namespace
# has nowhere to send packets anyway, and ttl=0 keeps them on the host if a command is ever run
# outside it by mistake.
#
# As root: unshare --net. Otherwise: unshare --user --map-root-user --net (unprivileged user
# namespaces); CMD then runs as root of its own user namespace, which is you outside it: the files
# it writes are yours and it has no privilege beyond the namespace.
#
# CMD sees RB_NETNS=1. When run inside a namespace made here (RB_NETNS=1 and loopback is the only
# interface), netns.sh runs CMD as it is. Exit status: CMD's, or 77 when the namespace cannot be
# made (so ctest can skip: SKIP_RETURN_CODE 77).
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"

die77() {
    echo "netns.sh: $*" >&2
    exit 77
}

only_loopback() {
    [ "$(ip -o link show 2>/dev/null | awk -F': ' '{print $2}' | tr '\n' ' ')" = "lo " ]
}

[ $# -gt 0 ] || { echo "usage: tools/netns.sh CMD [ARG...]" >&2; exit 2; }

if [ "${RB_NETNS_STAGE:-}" = inside ]; then
    unset RB_NETNS_STAGE
    ip link set lo up || die77 "cannot bring loopback up in the namespace"
    ip link set lo multicast on || die77 "cannot enable multicast on loopback"
    ip route add 224.0.0.0/4 dev lo || die77 "cannot route multicast (224.0.0.0/4) to loopback"
    export RB_NETNS=1
    exec "$@"
fi

if [ "${RB_NETNS:-}" = 1 ] && only_loopback; then
    exec "$@"
fi

command -v unshare >/dev/null || die77 "unshare not found (Debian: util-linux)"
command -v ip >/dev/null || die77 "ip not found (Debian: iproute2)"
if [ "$(id -u)" -eq 0 ]; then
    flags=(--net)
else
    flags=(--user --map-root-user --net)
fi
# Probe first, so that a refusal (no CAP_SYS_ADMIN, user namespaces disabled, a seccomp filter)
# gives 77 and is not confused with CMD's own exit status.
if ! err=$(unshare "${flags[@]}" true 2>&1); then
    die77 "cannot make a private network namespace (unshare ${flags[*]}: ${err:-refused})"
fi
RB_NETNS_STAGE=inside exec unshare "${flags[@]}" -- "$BASH" "$0" "$@"
