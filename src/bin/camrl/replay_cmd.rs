//! `camrl record-sim`: one simulated episode recorded as a rosbag2 (MCAP) bag, as
//! `camrl_crowd_sim` would publish it; `camrl replay`: a bag replayed offline through the
//! navigation core with a policy (ORCA or a trained model), summarised as a table.

use crate::common::{PolicyArgs, WorldArgs};
use crate::eval_cmd::parse_phase;
use anyhow::{bail, Context, Result};
use camrl::bag::{BagReader, ChunkCompression, ReadOptions, METADATA_FILE};
use camrl::nav::{NavConfig, Navigator, TickAction};
use camrl::nodes::crowd_sim::{record_episode, RecordConfig};
use camrl::nodes::nav::{replay, ReplayClock, ReplayConfig, ReplaySummary};
use camrl::policy::ModelMetadata;
use camrl::sim::{case_seed, scenario, Phase, Preset, SimConfig};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `camrl record-sim`.
#[derive(Args, Debug)]
pub struct RecordSimArgs {
    /// Bag directory to create, e.g. `bagfiles/circle5_orca_case0` (must not exist).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    world: WorldArgs,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Scenario seed (overrides `--case`).
    #[arg(long)]
    seed: Option<u64>,
    /// Case index within `--phase` (seed 1000 + i for test cases).
    #[arg(long, default_value_t = 0)]
    case: usize,
    /// Case set of `--case`.
    #[arg(long, default_value = "test", value_parser = parse_phase)]
    phase: Phase,
    /// MCAP chunk compression: `none`, `zstd` or `lz4`.
    #[arg(long, default_value = "none", value_parser = parse_compression)]
    compression: ChunkCompression,
    /// Replace `--out` if it is an existing bag directory (only metadata.yaml and .mcap files).
    #[arg(long)]
    force: bool,
}

fn parse_compression(s: &str) -> Result<ChunkCompression, String> {
    match s {
        "none" => Ok(ChunkCompression::None),
        "zstd" => Ok(ChunkCompression::Zstd),
        "lz4" => Ok(ChunkCompression::Lz4),
        other => Err(format!(
            "unknown compression `{other}` (expected none, zstd or lz4)"
        )),
    }
}

/// Removes `dir` if it holds nothing but a bag's files.
fn remove_bag_dir(dir: &Path) -> Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        let is_bag_file = path.is_file()
            && (path.extension().is_some_and(|e| e == "mcap")
                || path.file_name().is_some_and(|n| n == METADATA_FILE));
        if !is_bag_file {
            bail!(
                "{} is not a bag directory ({} is not a bag file); not removing it",
                dir.display(),
                path.display()
            );
        }
    }
    std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))
}

/// Runs `camrl record-sim`.
pub fn run_record(a: RecordSimArgs) -> Result<()> {
    let cfg = a.world.sim_config();
    let seed = a.seed.unwrap_or_else(|| case_seed(a.phase, a.case));
    if a.force && a.out.is_dir() {
        remove_bag_dir(&a.out)?;
    }
    let mut world = scenario::generate(a.world.scenario, &cfg, a.world.humans, seed);
    let mut policy = a.policy.build(&cfg)?;
    let mut config = RecordConfig::default();
    config.writer.compression = a.compression;
    for (k, v) in [
        ("camrl.scenario", a.world.scenario.to_string()),
        ("camrl.preset", a.world.preset.to_string()),
        ("camrl.robot_visible", a.world.visible.to_string()),
        ("camrl.safety_space", a.policy.safety_space.to_string()),
    ] {
        config.custom_data.insert(k.into(), v);
    }
    if let Some(model) = &a.policy.model {
        config
            .custom_data
            .insert("camrl.model".into(), model.display().to_string());
    }
    let rec = record_episode(
        &a.out,
        &mut world,
        &cfg,
        policy.as_mut(),
        a.case,
        seed,
        &config,
    )
    .with_context(|| format!("recording {}", a.out.display()))?;
    let e = &rec.episode;
    println!(
        "seed {seed}: {} after {:.2} s ({} steps), path {:.2} m, min separation {:.3} m",
        e.outcome, e.time, e.steps, e.path_length, e.min_separation
    );
    println!(
        "bag {} ({} messages):",
        rec.dir.display(),
        rec.metadata.message_count
    );
    for t in &rec.metadata.topics_with_message_count {
        println!(
            "  {:<12} {:<36} {}",
            t.topic_metadata.name, t.topic_metadata.type_name, t.message_count
        );
    }
    Ok(())
}

/// Arguments of `camrl replay`.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// Bag directory (with metadata.yaml) or .mcap file.
    bag: PathBuf,
    /// Policy: `orca` or a learned one (`cam_rl`, `sarl`, `lstm_rl`, `cadrl`); default: the
    /// architecture of `--model`, else `orca`.
    #[arg(long)]
    policy: Option<String>,
    /// Model file (safetensors) of a learned policy.
    #[arg(long)]
    model: Option<PathBuf>,
    /// ORCA robot's safety space, m.
    #[arg(long, default_value_t = 0.0)]
    safety_space: f64,
    /// Preset of the policy's reward and ORCA parameters (default: the bag's `camrl.preset`,
    /// else `paper`).
    #[arg(long)]
    preset: Option<Preset>,
    /// ROS clock: `auto` (/clock when recorded), `log` (log time) or `clock` (/clock).
    #[arg(long, default_value = "auto", value_parser = parse_clock)]
    clock: ReplayClock,
    /// Control period, s (default: the navigator's 0.25).
    #[arg(long)]
    control_period: Option<f64>,
    /// Speed cap, m/s (default: the navigator's).
    #[arg(long)]
    max_speed: Option<f64>,
    /// Acceleration limit, m/s² (default: the navigator's).
    #[arg(long)]
    max_accel: Option<f64>,
    /// Input timeout, s (default: the navigator's).
    #[arg(long)]
    input_timeout: Option<f64>,
    /// Goal timeout, s (default: the navigator's).
    #[arg(long)]
    goal_timeout: Option<f64>,
    /// Humans topic (TrackedHumanArray or People).
    #[arg(long, default_value = "/humans")]
    humans_topic: String,
    /// Odometry topic.
    #[arg(long, default_value = "/odom")]
    odom_topic: String,
    /// Goal topic.
    #[arg(long, default_value = "/goal_pose")]
    goal_topic: String,
    /// Recorded command topic.
    #[arg(long, default_value = "/cmd_vel")]
    cmd_vel_topic: String,
    /// Read what precedes the damage of a truncated bag instead of failing.
    #[arg(long)]
    allow_truncated: bool,
    /// Write every tick (time, action, reason, replayed and recorded command) to this CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
}

fn parse_clock(s: &str) -> Result<ReplayClock, String> {
    match s {
        "auto" => Ok(ReplayClock::Auto),
        "log" => Ok(ReplayClock::LogTime),
        "clock" => Ok(ReplayClock::ClockTopic),
        other => Err(format!(
            "unknown clock `{other}` (expected auto, log or clock)"
        )),
    }
}

/// The architecture name of a model file.
fn model_architecture(path: &Path) -> Result<String> {
    let meta = ModelMetadata::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(serde_json::to_value(meta.architecture)?
        .as_str()
        .unwrap_or_default()
        .to_string())
}

fn nav_config(a: &ReplayArgs) -> NavConfig {
    let d = NavConfig::default();
    NavConfig {
        control_period: a.control_period.unwrap_or(d.control_period),
        max_speed: a.max_speed.unwrap_or(d.max_speed),
        max_accel: a.max_accel.unwrap_or(d.max_accel),
        input_timeout: a.input_timeout.unwrap_or(d.input_timeout),
        goal_timeout: a.goal_timeout.unwrap_or(d.goal_timeout),
        ..d
    }
}

fn write_csv(path: &Path, s: &ReplaySummary) -> Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    writeln!(
        f,
        "time,stamp,action,reason,vx,vy,wz,recorded_vx,recorded_vy,recorded_wz,delta"
    )?;
    let num = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for t in &s.tick_log {
        let (action, cmd) = match t.action {
            TickAction::Command(c) => ("command", Some(c)),
            TickAction::Stop(c) => ("stop", Some(c)),
            TickAction::Silent => ("silent", None),
        };
        writeln!(
            f,
            "{},{},{action},{},{},{},{},{},{},{},{}",
            t.time,
            t.stamp,
            t.reason.unwrap_or(""),
            num(cmd.map(|c| c.vx)),
            num(cmd.map(|c| c.vy)),
            num(cmd.map(|c| c.wz)),
            num(t.recorded.map(|c| c.vx)),
            num(t.recorded.map(|c| c.vy)),
            num(t.recorded.map(|c| c.wz)),
            num(t.delta),
        )?;
    }
    f.flush()?;
    Ok(())
}

/// Runs `camrl replay`.
pub fn run_replay(a: ReplayArgs) -> Result<()> {
    let options = ReadOptions {
        allow_truncated: a.allow_truncated,
    };
    let bag = BagReader::open_with(&a.bag, &options)
        .with_context(|| format!("opening {}", a.bag.display()))?;
    let preset = match a.preset {
        Some(p) => p,
        None => match bag.metadata().and_then(|m| m.custom("camrl.preset")) {
            Some(p) => p
                .parse()
                .map_err(|e| anyhow::anyhow!("bag's camrl.preset `{p}`: {e}"))?,
            None => Preset::Paper,
        },
    };
    let policy_name = match (&a.policy, &a.model) {
        (Some(p), _) => p.clone(),
        (None, Some(model)) => model_architecture(model)?,
        (None, None) => "orca".to_string(),
    };
    if policy_name != "orca" {
        tch::set_num_threads(1);
    }
    let policy_args = PolicyArgs {
        policy: policy_name,
        model: a.model.clone(),
        safety_space: a.safety_space,
        nav_params: None,
        forecast: false,
        no_value_after_terminal: false,
        goal_first: false,
    };
    let sim_cfg = SimConfig::preset(preset);
    let policy = policy_args.build(&sim_cfg)?;
    let mut nav = Navigator::new(nav_config(&a), policy)?;
    let mut config = ReplayConfig {
        clock: a.clock,
        keep_ticks: a.csv.is_some(),
        ..ReplayConfig::default()
    };
    config.topics.humans = a.humans_topic.clone();
    config.topics.odom = a.odom_topic.clone();
    config.topics.goal = a.goal_topic.clone();
    config.topics.cmd_vel = a.cmd_vel_topic.clone();
    let summary = replay(&bag, &mut nav, &config)
        .with_context(|| format!("replaying {}", a.bag.display()))?;
    print!("{summary}");
    if let Some(path) = &a.csv {
        write_csv(path, &summary)?;
        println!("\nticks written to {}", path.display());
    }
    Ok(())
}
