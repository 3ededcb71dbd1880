#!/usr/bin/env bash
# Runs its arguments inside a fresh network namespace with only loopback up (multicast on,
# 224.0.0.0/4 routed to lo, as DDS discovery needs), refusing if any other interface is
# visible: nothing it starts can send a packet beyond this machine (DESIGN §8). Root:
# `unshare -n`; otherwise a user namespace too (`unshare -rn`). Used by test.sh, load.sh and
# demo_closed_loop.sh.
#   scripts/loopback.sh COMMAND [ARGS...]
set -euo pipefail
if [ "${1:-}" = "--inside" ]; then
  shift
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  if [ "$(ip -o link show | grep -vc ': lo:')" != "0" ]; then
    echo "loopback.sh: refusing to run: an interface other than lo is visible" >&2
    exit 1
  fi
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  exec "$@"
fi
[ $# -gt 0 ] || { echo "usage: scripts/loopback.sh COMMAND [ARGS...]" >&2; exit 2; }
self="$(cd "$(dirname "$0")" && pwd)/loopback.sh"
if [ "$(id -u)" = "0" ]; then
  exec unshare -n bash "$self" --inside "$@"
else
  exec unshare -rn bash "$self" --inside "$@"
fi
