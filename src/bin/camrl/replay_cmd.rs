//! `camrl record-sim`: one simulated episode recorded as a rosbag2 (MCAP) bag, as
//! `camrl_crowd_sim` would publish it; `camrl replay`: a bag replayed offline through the
//! navigation core with a policy (ORCA or a trained model), with `camrl_nav`'s parameter
//! files and schedule, summarised as a table.

use crate::common::{architecture_name, EpisodeArgs, PolicyArgs};
use anyhow::{bail, Context, Result};
use camrl::bag::{BagReader, ChunkCompression, ReadOptions, METADATA_FILE};
use camrl::nav::{Navigator, TickAction};
use camrl::nodes::crowd_sim::{record_episode, RecordConfig};
use camrl::nodes::nav::{
    build_policy, replay, NavNodeSetup, ReplayClock, ReplayConfig, ReplaySummary, NAV_PARAMS,
};
use camrl::policy::PolicyModel;
use camrl::ros::{NameResolver, NodeIdentity, ParamSet, ParamValue};
use camrl::sim::{Preset, RobotPolicy, SimConfig};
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
    episode: EpisodeArgs,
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
    if a.force && a.out.is_dir() {
        remove_bag_dir(&a.out)?;
    }
    let mut ep = a.episode.start()?;
    let seed = ep.seed;
    let (w, p) = (&a.episode.world, &a.episode.policy);
    let mut config = RecordConfig::default();
    config.writer.compression = a.compression;
    for (k, v) in [
        ("camrl.scenario", w.scenario.to_string()),
        ("camrl.preset", w.preset.to_string()),
        ("camrl.robot_visible", w.visible.to_string()),
        ("camrl.safety_space", p.safety_space.to_string()),
    ] {
        config.custom_data.insert(k.into(), v);
    }
    if let Some(model) = &p.model {
        config
            .custom_data
            .insert("camrl.model".into(), model.display().to_string());
    }
    let rec = record_episode(
        &a.out,
        &mut ep.world,
        &ep.cfg,
        ep.policy.as_mut(),
        a.episode.case.case,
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
    /// Bag directory (with metadata.yaml; MCAP or sqlite3 storage, zstd-compressed or not), or
    /// one .mcap / .db3 (/ .zstd) file.
    bag: PathBuf,
    /// `camrl_nav` parameter file(s), as the node takes them (`--params-file`, repeatable, in
    /// order): the navigator's configuration, the schedule (`tick_on_input`), the topics
    /// (`input_format`), the ROS clock (`use_sim_time`, when set) and — unless `--policy` or
    /// `--model` is given — the policy (`policy`, `model_path`) as the node builds it. The
    /// flags below override the files.
    #[arg(long = "params-file", value_name = "FILE")]
    params_files: Vec<PathBuf>,
    /// The node whose sections of the parameter files apply; relative topics resolve in its
    /// namespace.
    #[arg(long, default_value = "/camrl_nav")]
    node: String,
    /// Policy: `orca` or a learned one (`cam_rl`, `sarl`, `lstm_rl`, `cadrl`); default: the
    /// architecture of `--model`, else the parameter files' policy, else `orca`.
    #[arg(long)]
    policy: Option<String>,
    /// Model file (safetensors) of a learned policy.
    #[arg(long)]
    model: Option<PathBuf>,
    /// ORCA robot's safety space, m (with `--policy orca` or without parameter files).
    #[arg(long, default_value_t = 0.0)]
    safety_space: f64,
    /// Preset of the policy's reward and ORCA parameters (default: the bag's `camrl.preset`,
    /// else `paper`).
    #[arg(long)]
    preset: Option<Preset>,
    /// ROS clock: `auto` (/clock when recorded), `log` (log time) or `clock` (/clock)
    /// (default: from `use_sim_time` when a parameter file sets it, else `auto`).
    #[arg(long, value_parser = parse_clock)]
    clock: Option<ReplayClock>,
    /// Override of the node parameter `control_period`, s.
    #[arg(long)]
    control_period: Option<f64>,
    /// Override of the node parameter `max_speed`, m/s.
    #[arg(long)]
    max_speed: Option<f64>,
    /// Override of the node parameter `max_accel`, m/s².
    #[arg(long)]
    max_accel: Option<f64>,
    /// Override of the node parameter `input_timeout`, s.
    #[arg(long)]
    input_timeout: Option<f64>,
    /// Override of the node parameter `goal_timeout`, s.
    #[arg(long)]
    goal_timeout: Option<f64>,
    /// Humans topic (TrackedHumanArray or People) (default: the node's, `/humans`).
    #[arg(long)]
    humans_topic: Option<String>,
    /// Odometry topic (default: the node's, `/odom`).
    #[arg(long)]
    odom_topic: Option<String>,
    /// Goal topic (default: the node's, `/goal_pose`).
    #[arg(long)]
    goal_topic: Option<String>,
    /// Recorded command topic (default: the node's, `/cmd_vel`).
    #[arg(long)]
    cmd_vel_topic: Option<String>,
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

/// The node's set-up as `camrl_nav` would make it from the parameter files and the override
/// flags (defaults < files < flags; one table checks every value).
fn node_setup(a: &ReplayArgs) -> Result<NavNodeSetup> {
    let (namespace, name) = match a.node.rsplit_once('/') {
        Some(("", name)) => ("/", name),
        Some((namespace, name)) => (namespace, name),
        None => ("/", a.node.as_str()),
    };
    let identity = NodeIdentity::new(namespace, name).context("--node")?;
    let overrides: Vec<(String, ParamValue)> = [
        ("control_period", a.control_period),
        ("max_speed", a.max_speed),
        ("max_accel", a.max_accel),
        ("input_timeout", a.input_timeout),
        ("goal_timeout", a.goal_timeout),
    ]
    .into_iter()
    .filter_map(|(name, v)| v.map(|v| (name.to_string(), ParamValue::Double(v))))
    .collect();
    let params = ParamSet::load(
        NAV_PARAMS,
        &identity.fully_qualified_name(),
        &a.params_files,
        &overrides,
    )?;
    Ok(NavNodeSetup::new(
        NameResolver::new(identity, Vec::new()),
        params,
    )?)
}

/// The replay's policy: the flags' (as `camrl eval` builds it, the model file read once), or
/// without them the parameter files' (as the node builds it), or ORCA.
fn replay_policy(
    a: &ReplayArgs,
    bag: &BagReader,
    setup: &NavNodeSetup,
) -> Result<Box<dyn RobotPolicy>> {
    // NOTE: main() has set libtorch to one thread, as camrl_nav runs it.
    if a.policy.is_none() && a.model.is_none() && !a.params_files.is_empty() {
        return Ok(build_policy(&setup.config.policy, &setup.config.nav)?);
    }
    let preset = match a.preset {
        Some(p) => p,
        None => match bag.metadata().and_then(|m| m.custom("camrl.preset")) {
            Some(p) => p
                .parse()
                .map_err(|e| anyhow::anyhow!("bag's camrl.preset `{p}`: {e}"))?,
            None => Preset::Paper,
        },
    };
    let model = match &a.model {
        Some(path) => {
            Some(PolicyModel::load(path).with_context(|| format!("loading {}", path.display()))?)
        }
        None => None,
    };
    let policy_name = match (&a.policy, &model) {
        (Some(p), _) => p.clone(),
        (None, Some(model)) => architecture_name(model.architecture())?,
        (None, None) => "orca".to_string(),
    };
    let policy_args = PolicyArgs {
        policy: policy_name,
        model: a.model.clone(),
        safety_space: a.safety_space,
        ..PolicyArgs::default()
    };
    policy_args
        .prepare_with(&SimConfig::preset(preset), model)?
        .build()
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
    let setup = node_setup(&a)?;
    let policy = replay_policy(&a, &bag, &setup)?;
    let mut nav = Navigator::new(setup.config.nav.clone(), policy)?;
    let mut config = ReplayConfig::for_node(&setup);
    config.keep_ticks = a.csv.is_some();
    if let Some(clock) = a.clock {
        config.clock = clock;
    }
    let topics = &mut config.topics;
    for (topic, flag) in [
        (&mut topics.humans, &a.humans_topic),
        (&mut topics.odom, &a.odom_topic),
        (&mut topics.goal, &a.goal_topic),
        (&mut topics.cmd_vel, &a.cmd_vel_topic),
    ] {
        if let Some(name) = flag {
            topic.clone_from(name);
        }
    }
    let summary = replay(&bag, &mut nav, &config)
        .with_context(|| format!("replaying {}", a.bag.display()))?;
    print!("{summary}");
    if let Some(path) = &a.csv {
        write_csv(path, &summary)?;
        println!("\nticks written to {}", path.display());
    }
    Ok(())
}
