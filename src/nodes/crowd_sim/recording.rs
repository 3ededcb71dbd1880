//! Bags of `camrl_crowd_sim`'s traffic, both named by one [`SimTopics`]:
//! - [`BagRecorder`]: the live node's [`SimRecorder`] (`record_bag`), every published state,
//!   received command and `~/episode` message as it happens;
//! - [`record_episode`]: one simulated episode run in-process, written as the bag that
//!   `ros2 bag record` would make of `camrl_crowd_sim` driving a robot.
//!
//! How an episode is recorded by [`record_episode`]:
//! 1. the episode is run by [`crate::sim::run_episode`] itself (so its record is the one
//!    `camrl sim` prints), with the robot's policy wrapped by a recorder;
//! 2. before each decision, at simulated time t, the recorder writes what the simulator
//!    publishes: `/clock`, `/tf` (odom → base_link), `odom` (twist in the base frame),
//!    `humans`, `goal_pose` (re-published every step, as the node's `goal_timeout` expects);
//! 3. the policy decides; its velocity, rotated into the base frame, is written as `cmd_vel`
//!    at t (after the inputs, so equal log times keep the causal order);
//! 4. after the last step the final state is written once more (no `cmd_vel`), and the
//!    episode's outcome goes into `custom_data` (`camrl.outcome`, `camrl.steps`, …).
//!
//! Frames, as `camrl_crowd_sim` publishes them: the simulator's world frame is the odom
//! frame. The holonomic base never turns (`cmd_vel.angular.z = 0`), so its yaw stays at
//! [`RecordConfig::base_yaw`] (default 0: `base_link` aligned with `odom`, which makes the
//! base ↔ odom rotation of commands and twists exact); the simulator's own `heading`
//! (direction of motion) is not the base yaw.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::messages::{clock_msg, goal_msg, humans_msg, odometry_msg, tf_msg, SimStateMessages};
use super::node::{ReceivedCommand, SimRecorder};
use super::params::CrowdSimConfig;
use super::topics::SimTopics;
use crate::bag::{BagError, BagMetadata, BagWriter, TopicHandle, WriterOptions};
use crate::geometry::Vec2;
use crate::nav::{odom_to_base, Command};
use crate::nodes::nav::twist_from_command;
use crate::nodes::{BASE_FRAME, ODOM_FRAME};
use crate::ros::msgs::camrl_msgs::TrackedHumanArray;
use crate::ros::msgs::geometry_msgs::{PoseStamped, Twist, TwistStamped};
use crate::ros::msgs::nav_msgs::Odometry;
use crate::ros::msgs::rosgraph_msgs::Clock;
use crate::ros::msgs::std_msgs::{Header, StringMsg};
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::qos;
use crate::sim::{
    run_episode, AgentState, EpisodeRecord, ObservableState, Observation, PolicyError, RobotPolicy,
    SimConfig, SimError, World,
};

/// How an episode is recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordConfig {
    /// Topic names.
    pub topics: SimTopics,
    /// Fixed frame of odometry, humans and goal (default: `odom`).
    pub odom_frame: String,
    /// Robot body frame (default: `base_link`).
    pub base_frame: String,
    /// Yaw of the base in the odom frame for the whole episode, rad (default: `0.0`, as
    /// `camrl_crowd_sim`).
    pub base_yaw: f64,
    /// Bag writer options.
    pub writer: WriterOptions,
    /// Extra `custom_data` entries (e.g. `camrl.scenario`), written with the outcome.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for RecordConfig {
    fn default() -> Self {
        RecordConfig {
            topics: SimTopics::default(),
            odom_frame: ODOM_FRAME.into(),
            base_frame: BASE_FRAME.into(),
            base_yaw: 0.0,
            writer: WriterOptions::default(),
            custom_data: BTreeMap::new(),
        }
    }
}

/// What a recording produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// The episode, as [`run_episode`] reports it.
    pub episode: EpisodeRecord,
    /// The bag's metadata.
    pub metadata: BagMetadata,
}

/// Simulated time → bag time, ns.
fn time_ns(t: f64) -> Result<u64, BagError> {
    if t.is_finite() && t >= 0.0 {
        Ok((t * 1e9).round() as u64)
    } else {
        Err(BagError::BadTime { time: t })
    }
}

struct Handles {
    clock: TopicHandle,
    tf: TopicHandle,
    odom: TopicHandle,
    humans: TopicHandle,
    goal: TopicHandle,
    cmd_vel: TopicHandle,
}

/// Writes the simulator's topics around the robot policy's decisions.
struct Recorder<'a, 'p> {
    inner: &'a mut (dyn RobotPolicy + 'p),
    bag: BagWriter,
    topics: Handles,
    yaw: f64,
    odom_frame: &'a str,
    base_frame: &'a str,
    error: Option<BagError>,
}

impl Recorder<'_, '_> {
    /// Stage 2 of the module docs.
    fn state(
        &mut self,
        robot: &AgentState,
        humans: &[ObservableState],
        t: f64,
    ) -> Result<(), BagError> {
        let (yaw, odom, base) = (self.yaw, self.odom_frame, self.base_frame);
        let ns = time_ns(t)?;
        self.bag.write(self.topics.clock, ns, &clock_msg(t))?;
        self.bag
            .write(self.topics.tf, ns, &tf_msg(robot, yaw, t, odom, base))?;
        self.bag.write(
            self.topics.odom,
            ns,
            &odometry_msg(robot, yaw, t, odom, base),
        )?;
        self.bag
            .write(self.topics.humans, ns, &humans_msg(humans, t, odom))?;
        self.bag
            .write(self.topics.goal, ns, &goal_msg(robot.goal, t, odom))
    }

    /// Stage 3 of the module docs.
    fn command(&mut self, v_odom: Vec2, t: f64) -> Result<(), BagError> {
        let v = odom_to_base(v_odom, self.yaw);
        let cmd = Command {
            vx: v.x,
            vy: v.y,
            wz: 0.0,
            stamp: t,
        };
        self.bag
            .write(self.topics.cmd_vel, time_ns(t)?, &twist_from_command(&cmd))
    }

    fn fail(&mut self, e: BagError) -> PolicyError {
        let msg = format!("recording failed: {e}");
        self.error = Some(e);
        PolicyError::Backend(msg)
    }
}

impl RobotPolicy for Recorder<'_, '_> {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn act(&mut self, obs: &Observation<'_>) -> Result<Vec2, PolicyError> {
        if let Err(e) = self.state(obs.robot, obs.humans, obs.time) {
            return Err(self.fail(e));
        }
        let v = self.inner.act(obs)?;
        if let Err(e) = self.command(v, obs.time) {
            return Err(self.fail(e));
        }
        Ok(v)
    }

    fn attention(&self) -> Option<&[f32]> {
        self.inner.attention()
    }
}

/// Why an episode could not be recorded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// Writing the bag failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The simulated episode failed.
    #[error("simulation failed: {0}")]
    Sim(#[from] SimError),
}

/// Runs `policy` on `world` (case `case`, scenario seed `seed`) until the episode ends and
/// records it as the bag directory `dir` (see the module docs; `dir` must not exist).
pub fn record_episode(
    dir: impl AsRef<Path>,
    world: &mut World,
    cfg: &SimConfig,
    policy: &mut dyn RobotPolicy,
    case: usize,
    seed: u64,
    config: &RecordConfig,
) -> Result<RecordSummary, RecordError> {
    let mut bag = BagWriter::create(dir.as_ref(), &config.writer)?;
    let t = &config.topics;
    let topics = Handles {
        clock: bag.add_topic::<Clock>(t.clock.as_str(), &qos::CLOCK)?,
        tf: bag.add_topic::<TFMessage>(t.tf.as_str(), &qos::TF)?,
        odom: bag.add_topic::<Odometry>(t.odom.as_str(), &qos::SENSOR_DATA)?,
        humans: bag.add_topic::<TrackedHumanArray>(t.humans.as_str(), &qos::SENSOR_DATA)?,
        goal: bag.add_topic::<PoseStamped>(t.goal.as_str(), &qos::RELIABLE)?,
        cmd_vel: bag.add_topic::<Twist>(t.cmd_vel.as_str(), &qos::COMMAND)?,
    };
    let policy_name = policy.name();
    let mut recorder = Recorder {
        inner: policy,
        bag,
        topics,
        yaw: config.base_yaw,
        odom_frame: &config.odom_frame,
        base_frame: &config.base_frame,
        error: None,
    };
    let result = run_episode(world, cfg, &mut recorder, case, seed, false);
    let episode = match result {
        Ok((episode, _)) => episode,
        // A recording failure surfaces as the policy's error: report the bag's own.
        Err(e) => {
            return Err(recorder
                .error
                .take()
                .map_or(RecordError::Sim(e), RecordError::Bag))
        }
    };
    recorder.state(&world.robot, &world.observed_humans(), world.time)?;
    let mut bag = recorder.bag;
    for (k, v) in &config.custom_data {
        bag.set_custom_data(k.clone(), v.clone());
    }
    let entries = [
        ("camrl.policy", policy_name),
        ("camrl.case", case.to_string()),
        ("camrl.seed", seed.to_string()),
        ("camrl.humans", world.humans.len().to_string()),
        ("camrl.time_step", cfg.time_step.to_string()),
        ("camrl.outcome", episode.outcome.to_string()),
        ("camrl.steps", episode.steps.to_string()),
        ("camrl.episode_time", format!("{:.3}", episode.time)),
    ];
    for (k, v) in entries {
        bag.set_custom_data(k, v);
    }
    let dir = bag.dir().to_path_buf();
    let metadata = bag.finish()?;
    Ok(RecordSummary {
        dir,
        episode,
        metadata,
    })
}

/// Records the live node's traffic into a rosbag2 MCAP bag ([`SimRecorder`] over
/// [`BagWriter`]); [`BagRecorder::finish`] completes the bag, also after a failed run, so
/// that what was recorded stays readable.
pub struct BagRecorder {
    writer: BagWriter,
    clock: TopicHandle,
    goal: TopicHandle,
    humans: TopicHandle,
    odom: TopicHandle,
    tf: TopicHandle,
    cmd_vel: TopicHandle,
    episode: TopicHandle,
    stamped: bool,
    base_frame: String,
}

impl BagRecorder {
    /// Creates the bag directory `dir` (it must not exist) with the node's topics and the
    /// run's scenario in `custom_data`.
    pub fn create(
        dir: &Path,
        topics: &SimTopics,
        config: &CrowdSimConfig,
    ) -> Result<Self, BagError> {
        let mut writer = BagWriter::create(dir, &WriterOptions::default())?;
        let clock = writer.add_topic::<Clock>(topics.clock.as_str(), &qos::CLOCK)?;
        let goal = writer.add_topic::<PoseStamped>(topics.goal.as_str(), &qos::RELIABLE)?;
        let humans =
            writer.add_topic::<TrackedHumanArray>(topics.humans.as_str(), &qos::SENSOR_DATA)?;
        let odom = writer.add_topic::<Odometry>(topics.odom.as_str(), &qos::SENSOR_DATA)?;
        let tf = writer.add_topic::<TFMessage>(topics.tf.as_str(), &qos::TF)?;
        let cmd_vel = if config.stamped_cmd_vel {
            writer.add_topic::<TwistStamped>(topics.cmd_vel.as_str(), &qos::COMMAND)?
        } else {
            writer.add_topic::<Twist>(topics.cmd_vel.as_str(), &qos::COMMAND)?
        };
        let episode = writer.add_topic::<StringMsg>(topics.episode.as_str(), &qos::RELIABLE)?;
        writer.set_custom_data("camrl.scenario", config.scenario.to_string());
        writer.set_custom_data("camrl.preset", config.sim.preset.to_string());
        writer.set_custom_data("camrl.humans", config.n_humans.to_string());
        writer.set_custom_data("camrl.first_case", config.first_case.to_string());
        Ok(BagRecorder {
            writer,
            clock,
            goal,
            humans,
            odom,
            tf,
            cmd_vel,
            episode,
            stamped: config.stamped_cmd_vel,
            base_frame: config.base_frame.clone(),
        })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        self.writer.dir()
    }

    /// Writes the footer and `metadata.yaml`.
    pub fn finish(self) -> Result<BagMetadata, BagError> {
        self.writer.finish()
    }
}

impl SimRecorder for BagRecorder {
    fn state(&mut self, t: u64, m: &SimStateMessages) -> Result<(), String> {
        let w = &mut self.writer;
        w.write(self.clock, t, &m.clock)
            .and_then(|()| w.write(self.goal, t, &m.goal))
            .and_then(|()| w.write(self.humans, t, &m.humans))
            .and_then(|()| w.write(self.odom, t, &m.odom))
            .and_then(|()| w.write(self.tf, t, &m.tf))
            .map_err(|e| e.to_string())
    }

    fn command(&mut self, t: u64, cmd: &ReceivedCommand) -> Result<(), String> {
        let result = match (self.stamped, cmd.stamp) {
            (true, Some(stamp)) => {
                let msg = TwistStamped {
                    header: Header::new(stamp, self.base_frame.clone()),
                    twist: cmd.twist,
                };
                self.writer.write(self.cmd_vel, t, &msg)
            }
            _ => self.writer.write(self.cmd_vel, t, &cmd.twist),
        };
        result.map_err(|e| e.to_string())
    }

    fn episode(&mut self, t: u64, msg: &StringMsg) -> Result<(), String> {
        self.writer
            .write(self.episode, t, msg)
            .map_err(|e| e.to_string())
    }
}
