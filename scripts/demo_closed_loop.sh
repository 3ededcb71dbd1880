#!/usr/bin/env bash
# The main job: the CAM-RL navigation node driving a simulated robot through the paper's crowd,
# closed over DDS. Builds the release binaries, then — inside a fresh network namespace with
# only loopback up (DESIGN §8: no packet can leave this machine) — starts `camrl_nav`
# (the shipped model models/cam_rl.safetensors, lockstep) and `camrl_crowd_sim` (paper preset,
# circle crossing) as two processes, runs a few test cases, prints the metrics table and
# writes the report and a trajectory plot of the first episode.
#
#   scripts/demo_closed_loop.sh                  # 10 episodes, 10 humans
#   EPISODES=20 HUMANS=5 scripts/demo_closed_loop.sh
#   OUT=runs/my_demo MODEL=path/to/model.safetensors scripts/demo_closed_loop.sh
#
# Outputs (OUT, default runs/closed_loop/): report.json (same format as `camrl eval`),
# metrics.md (the table), trajectory.png, camrl_nav.log, camrl_crowd_sim.log. docs/closed_loop.md explains it all.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

EPISODES=${EPISODES:-10}
HUMANS=${HUMANS:-10}
SCENARIO=${SCENARIO:-circle}
FIRST_CASE=${FIRST_CASE:-0}
OUT=${OUT:-runs/closed_loop}
MODEL=${MODEL:-models/cam_rl.safetensors}
DOMAIN=${DEMO_DOMAIN_ID:-42}

if [ "${CAMRL_DEMO_INNER:-}" != "1" ]; then
  ./scripts/setup.sh
  echo "== building the release binaries (camrl_nav, camrl_crowd_sim)"
  cargo build --release --bin camrl_nav --bin camrl_crowd_sim
  # Re-enter this script inside a loopback-only network namespace (scripts/loopback.sh).
  export CAMRL_DEMO_INNER=1 EPISODES HUMANS SCENARIO FIRST_CASE OUT MODEL DEMO_DOMAIN_ID=$DOMAIN
  exec "$root/scripts/loopback.sh" bash "$root/scripts/demo_closed_loop.sh" "$@"
fi

# --- inside the namespace (loopback.sh brought lo up and refused any other interface) ---
export ROS_DOMAIN_ID=$DOMAIN ROS_LOCALHOST_ONLY=1 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export RUST_LOG=${RUST_LOG:-info,rustdds=warn,ros2_client=warn}
mkdir -p "$OUT"

if [ -f "$MODEL" ]; then
  policy=(-p policy:=learned -p "model_path:=$MODEL")
  name=cam_rl
  echo "== policy: the learned CAM-RL network of $MODEL"
else
  policy=(-p policy:=orca)
  name=orca
  cat >&2 <<EOF

  ##########################################################################################
  ##  NOTE: $MODEL is missing.
  ##  This demo FALLS BACK TO policy: orca (RVO2's ORCA as the robot policy), not CAM-RL.
  ##  Train a model (camrl train --config params/train_cam_rl.yaml) or run with
  ##  MODEL=path/to/model.safetensors to see the learned policy.
  ##########################################################################################

EOF
fi

echo "== camrl_nav (${name}, lockstep) and camrl_crowd_sim (${SCENARIO}, ${HUMANS} humans, ${EPISODES} episodes) on loopback DDS domain $DOMAIN"
./target/release/camrl_nav --ros-args "${policy[@]}" \
  -p tick_on_input:=true -p use_sim_time:=true -p goal_timeout:=.inf \
  >"$OUT/camrl_nav.log" 2>&1 &
nav_pid=$!
stop_nav() {
  if kill -0 "$nav_pid" 2>/dev/null; then
    kill -INT "$nav_pid" 2>/dev/null || true
    wait "$nav_pid" 2>/dev/null || true
  fi
}
trap stop_nav EXIT

start=$(date +%s.%N)
status=0
./target/release/camrl_crowd_sim --ros-args \
  -p "scenario:=$SCENARIO" -p preset:=paper -p "humans:=$HUMANS" \
  -p "first_case:=$FIRST_CASE" -p "episodes:=$EPISODES" -p lockstep:=true \
  -p "report_policy:=$name" \
  -p "results_json:=$OUT/report.json" -p "trajectory_png:=$OUT/trajectory.png" \
  >"$OUT/metrics.md" 2>"$OUT/camrl_crowd_sim.log" || status=$?
end=$(date +%s.%N)
stop_nav

if [ "$status" != "0" ]; then
  echo "demo_closed_loop.sh: camrl_crowd_sim failed (exit $status); last lines of the logs:" >&2
  tail -n 15 "$OUT/camrl_crowd_sim.log" >&2
  echo "--- camrl_nav" >&2
  tail -n 15 "$OUT/camrl_nav.log" >&2
  exit "$status"
fi
grep -h "episode .*/.* case" "$OUT/camrl_crowd_sim.log" | sed 's/^.*\] /  /' || true
echo
cat "$OUT/metrics.md"
echo
awk -v n="$EPISODES" -v a="$start" -v b="$end" 'BEGIN { printf "== %d episodes over DDS in %.1f s\n", n, b - a }'
echo "== report: $OUT/report.json, trajectory of the first episode: $OUT/trajectory.png, logs: $OUT/*.log"
