//! `camrl_nav`: the CAM-RL crowd navigation node (ROS 2 Jazzy, `ros2-client` on RustDDS).
//!
//! ```text
//! camrl_nav [--print-params] [--print-param-table] --ros-args
//!     [-r __ns:=/robot1] [-r cmd_vel:=/base/cmd_vel] [-p max_speed:=0.8]
//!     [--params-file params/camrl_nav.yaml] [--log-level debug]
//! ```
//!
//! 1. [`startup::start`]: `--ros-args` parsed, parameters merged and validated (any error
//!    exits with status 2 and names the parameter and where its value came from), the full
//!    parameter set logged once;
//! 2. the policy is built (model file or ORCA);
//! 3. the node runs on a loopback-only DDS participant unless
//!    `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` (`ROS_DOMAIN_ID` honoured) until SIGINT or
//!    SIGTERM, then shuts down cleanly (node dropped, spinner awaited, context dropped).
//!
//! Exit status: 0 after a signal, 2 for invalid arguments, parameters or model, 1 for
//! failures at run time.

use std::process::ExitCode;

use camrl::nodes::nav::{build_policy, NavNode, NavNodeSetup, NODE_NAME};
use camrl::ros::startup::{self, Failure};
use camrl::ros::DdsConfig;

fn main() -> ExitCode {
    startup::exit(NODE_NAME, run())
}

fn run() -> Result<(), Failure> {
    let about = "The CAM-RL crowd navigation node: tracked humans + odometry + goal → cmd_vel.";
    let Some((_, setup)) = startup::start::<NavNodeSetup>(about)? else {
        return Ok(());
    };
    let fqn = setup.identity.fully_qualified_name();
    log::info!("{NODE_NAME} {fqn} configuration: {:?}", setup.config);
    // Small batches: libtorch's intra-op threads cost more than they bring (policy docs).
    tch::set_num_threads(1);
    let policy = build_policy(&setup.config.policy, &setup.config.nav).map_err(Failure::config)?;
    let dds = DdsConfig::from_env().map_err(Failure::config)?;
    startup::runtime(2)?.block_on(async move {
        let context = dds.context().map_err(Failure::runtime)?;
        let node = NavNode::start_with_policy(&context, setup, policy).map_err(Failure::runtime)?;
        let why = startup::wait_for_signal(|| node.is_running()).await?;
        log::info!("{NODE_NAME}: {why}, shutting down");
        node.shutdown().await;
        drop(context);
        Ok(())
    })
}
