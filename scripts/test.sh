#!/usr/bin/env bash
# The whole test suite, as CI runs it: set-up, then formatting, lints and every test inside a
# fresh network namespace with only loopback up, so no packet can leave this machine
# (DESIGN §8). Works from a fresh clone with nothing prepared.
#
# Lints and tests use the release profile, the one ./scripts/demo.sh builds: one build of
# every dependency serves both (the dev profile was a second full build, the larger part of
# this script's time on a fresh clone), and the timing-sensitive DDS tests run on optimised
# code as the demo does.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

./scripts/setup.sh
# Fetch crates while the network is still there; everything after runs offline.
cargo fetch --locked 2>/dev/null || cargo fetch

inner=$(cat <<'EOS'
set -euo pipefail
export CARGO_NET_OFFLINE=true
export CYCLONEDDS_URI="file://$PWD/params/cyclone-loopback.xml"
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (release profile)"
cargo clippy --release --all-targets -- -D warnings
echo "== cargo test (release profile)"
cargo test --release "$@"
EOS
)
# Inside a loopback-only network namespace (scripts/loopback.sh).
exec ./scripts/loopback.sh bash -c "$inner" bash "$@"
