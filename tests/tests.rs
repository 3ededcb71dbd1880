//! Integration tests, built as one binary. Each module's purpose is on its line.

// Bad input along the node's pure path (messages → conversion → Navigator): property test that every command is finite, limited, and zero within a period of stale/invalid input; 0/10 000 humans, huge coordinates, out-of-order stamps.
#[cfg(feature = "ros")]
mod nav_bad_input;
// Navigation core scenarios: stale/invalid/goal output rule, limits, frames, closed loop with the simulator.
mod nav_core;
// Paired comparison of two real evaluations (ORCA safety space 0 vs 0.15, 20 cases): pairing, counts, Wilcoxon vs a direct computation, `camrl compare`; `camrl sim --csv`.
mod eval_compare;
// `camrl bench` on a tiny budget: every figure next to its yardstick, the shipped file's decision mid-crossing, a missing file warned of.
mod bench_cli;
// `camrl reproduce` on 2 cases with the shipped models: every row, as deployed and with a visible robot (--add-visible), Table 5 sections.
mod reproduce;
// Training end to end on a tiny budget: loss, model file, resume.
mod train_smoke;
// ROS 2 over loopback DDS: Twist round trips camrl -> camrl and Cyclone DDS -> camrl on resolved topics (5 s timeouts).
#[cfg(feature = "ros")]
mod ros_pubsub;
// The camrl_nav node over loopback DDS: watchdog, one-shot goal, dropped tracks, invalid input, TF (base_link humans, map goal, stalled /tf), unmatched cmd_vel, lockstep, model file, names, the binary's --ros-args, exit codes, final zero on SIGINT/SIGTERM, /rosout, lifecycle (autostart false, change_state up and down, get_state, transition events), the navigate_to_pose action (feedback, cancel, success, preemption, invalid goals), parameter services in both service mappings (describe with ranges, list, get, a set obeyed, static refused), param docs.
#[cfg(feature = "ros")]
mod ros_nav_node;
// camrl_nav against Cyclone DDS (Python peer, scripts/cyclone_peer.py): sim-time inputs in; Twist/TwistStamped, markers, diagnostics decoded out.
#[cfg(feature = "ros")]
mod ros_interop;
// rosbag2 MCAP bags: record a simulated episode, read it back against the simulation, replay it through the navigator (ORCA reproduces its commands), damaged files, rosbags cross-check.
#[cfg(feature = "ros")]
mod bag_replay;
// Bags from real robots: sqlite3 storage and rosbag2 zstd compression (file, message) written by rosbags, read back against what was written, replayed; damaged databases, layouts, values and zstd streams, unsupported formats.
#[cfg(feature = "ros")]
mod bag_sqlite;
// Closed loop over DDS, separate processes: camrl_crowd_sim (lockstep) + camrl_nav (tick_on_input) reproduce the in-process evaluation case by case (ORCA, learned CAM-RL; 20 cases).
#[cfg(feature = "ros")]
mod closed_loop;
// Fuzzing on stable: CDR of every subscribed type, parameter files, --ros-args, bags, model files over a committed corpus plus a bounded mutation loop; the long run of docs/reliability.md.
#[cfg(feature = "ros")]
mod fuzz;
// Missing, corrupt and wrong model and bag files at the command line (camrl eval/sim/replay, camrl_nav): status 2, the file named, no panic, bounded time.
#[cfg(feature = "ros")]
mod cli_bad_files;
// `camrl load`: a camrl_nav process under humans at 20 Hz × 10, 1 kHz × 100 and 30 Hz × 1 000 over loopback DDS: keeps deciding within limits, accounts for its inputs, bounded memory, clean SIGTERM.
#[cfg(feature = "ros")]
mod load;
// Faults with the real processes: camrl_crowd_sim killed (SIGKILL) and restarted mid-episode, then stopped with SIGTERM: camrl_nav stops the robot within input_timeout and recovers; the bags are cleanly truncated or complete, no half report.
#[cfg(feature = "ros")]
mod process_faults;
// The colcon package: `colcon build` (colcon-ros-cargo + cargo-ament-build) into a temporary workspace reusing this build; the install tree (lib/camrl executables, share/camrl params, launch files, models, ament index, setup scripts); the installed node and CLI run from it as the launch files start them.
#[cfg(feature = "ros")]
mod colcon_package;
