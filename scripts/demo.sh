#!/usr/bin/env bash
# The main job: evaluates the ORCA robot on the paper preset (circle crossing, 10 humans,
# 500 test cases) and prints the metrics table; writes the JSON report and one trajectory plot.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
./scripts/setup.sh
cargo build --release --bin camrl
./target/release/camrl eval --policy orca --scenario circle --humans 10 --cases 500 --preset paper
./target/release/camrl sim --policy orca --scenario circle --humans 10 --case 0 --plot runs/demo/orca_case0.png
