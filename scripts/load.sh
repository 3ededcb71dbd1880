#!/usr/bin/env bash
# `camrl load` (the camrl_nav process under input load, issue 11) inside a fresh network
# namespace with only loopback up, as ./scripts/test.sh runs the tests: no packet can leave
# this machine (DESIGN §8). Builds the release binaries first. Arguments go to `camrl load`,
# e.g. ./scripts/load.sh --seconds 20 --json docs/bench/load.json
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
./scripts/setup.sh >/dev/null
cargo build --release --bins
inner=$(cat <<'EOS'
set -euo pipefail
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
if [ "$(ip -o link show | grep -vc ': lo:')" != "0" ]; then
  echo "load.sh: refusing to run: an interface other than lo is visible" >&2
  exit 1
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec ./target/release/camrl load "$@"
EOS
)
if [ "$(id -u)" = "0" ]; then
  exec unshare -n bash -c "$inner" bash "$@"
else
  exec unshare -rn bash -c "$inner" bash "$@"
fi
