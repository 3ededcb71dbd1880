#!/usr/bin/env bash
# The main job: the closed-loop demo. `camrl_nav` (the shipped CAM-RL model) and
# `camrl_crowd_sim` (paper preset) run as two processes over loopback-only DDS inside a
# network namespace; a few episodes, the metrics table, a trajectory plot. See
# scripts/demo_closed_loop.sh for its options and docs/closed_loop.md for how it works.
set -euo pipefail
exec "$(cd "$(dirname "$0")" && pwd)/demo_closed_loop.sh" "$@"
