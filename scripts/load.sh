#!/usr/bin/env bash
# `camrl load` (the camrl_nav process under input load, issue 11) inside a loopback-only
# network namespace (scripts/loopback.sh, as ./scripts/test.sh runs the tests): no packet can
# leave this machine (DESIGN §8). Builds the release binaries first. Arguments go to
# `camrl load`, e.g. ./scripts/load.sh --seconds 20 --json docs/bench/load.json
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
./scripts/setup.sh >/dev/null
cargo build --release --bins
exec ./scripts/loopback.sh ./target/release/camrl load "$@"
