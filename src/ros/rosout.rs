//! `/rosout`: the program's own `log` records, also published as `rcl_interfaces/msg/Log`
//! on the node's rosout writer, so that `ros2 topic echo /rosout`, rqt_console and bag
//! recordings see what the node logs, as with rclcpp.
//!
//! How it works:
//! 1. the binaries' start-up installs [`RosoutLogger`] around the terminal logger
//!    (`startup.rs`); every record still goes to the terminal first;
//! 2. a node that wants its records on `/rosout` [`attach`]es its ros2-client logging handle
//!    once it exists (`--disable-rosout-logs` keeps it off) and [`detach`]es it before it is
//!    dropped;
//! 3. records of this program's own modules (targets starting with [`OWN_TARGET`]) that the
//!    terminal logger lets through are forwarded; the DDS crates' records are not, so that
//!    publishing a record cannot log, and so publish, again (a thread-local guard stops any
//!    other re-entry).
//!
//! The stamp is the system clock (the logger has no ROS clock; rclcpp's is the node clock,
//! equal unless `use_sim_time`). The logger name is the node's, as rclcpp writes it
//! (`robot1.camrl_nav` for `/robot1/camrl_nav`).

use std::cell::Cell;
use std::sync::{Mutex, PoisonError};

use ros2_client::builtin_interfaces::Time;
use ros2_client::log::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};

/// Records whose target starts with this are forwarded (the crate and its binaries).
pub const OWN_TARGET: &str = "camrl";

/// The attached node: its fully qualified name, rosout logger name and handle.
static SINK: Mutex<Option<(String, String, NodeLoggingHandle)>> = Mutex::new(None);

thread_local! {
    static FORWARDING: Cell<bool> = const { Cell::new(false) };
}

/// rclcpp's logger name of node `fqn`: `/robot1/camrl_nav` → `robot1.camrl_nav`.
pub fn logger_name(fqn: &str) -> String {
    fqn.trim_start_matches('/').replace('/', ".")
}

/// Forwards this program's records to `/rosout` through `handle` from now on (replacing any
/// node attached before): the node of fully qualified name `fqn`.
pub fn attach(fqn: &str, handle: NodeLoggingHandle) {
    let mut sink = SINK.lock().unwrap_or_else(PoisonError::into_inner);
    *sink = Some((fqn.to_string(), logger_name(fqn), handle));
}

/// Stops forwarding to the node `fqn`, if it is the one attached.
pub fn detach(fqn: &str) {
    let mut sink = SINK.lock().unwrap_or_else(PoisonError::into_inner);
    if sink.as_ref().is_some_and(|(f, _, _)| f == fqn) {
        *sink = None;
    }
}

fn level(l: log::Level) -> LogLevel {
    match l {
        log::Level::Error => LogLevel::Error,
        log::Level::Warn => LogLevel::Warn,
        log::Level::Info => LogLevel::Info,
        log::Level::Debug | log::Level::Trace => LogLevel::Debug,
    }
}

/// A `log` logger that writes through `inner` and forwards this program's records to the
/// attached node's `/rosout` (module docs).
#[derive(Debug)]
pub struct RosoutLogger<L> {
    inner: L,
}

impl<L: log::Log> RosoutLogger<L> {
    /// `inner` (e.g. env_logger's), with forwarding.
    pub fn new(inner: L) -> Self {
        RosoutLogger { inner }
    }

    fn forward(record: &log::Record<'_>) {
        if !record.target().starts_with(OWN_TARGET) || FORWARDING.with(Cell::get) {
            return;
        }
        // `try_lock`: a record logged while another thread publishes one is not worth a wait.
        let Ok(sink) = SINK.try_lock() else {
            return;
        };
        let Some((_, name, handle)) = sink.as_ref() else {
            return;
        };
        FORWARDING.with(|f| f.set(true));
        handle.rosout_raw(
            Time::now(),
            level(record.level()),
            name,
            &record.args().to_string(),
            record.file().unwrap_or(""),
            record.module_path().unwrap_or(""),
            record.line().unwrap_or(0),
        );
        FORWARDING.with(|f| f.set(false));
    }
}

impl<L: log::Log> log::Log for RosoutLogger<L> {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        self.inner.enabled(metadata)
    }

    fn log(&self, record: &log::Record<'_>) {
        if !self.inner.enabled(record.metadata()) {
            return;
        }
        self.inner.log(record);
        Self::forward(record);
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logger_names_are_rclcpp_style() {
        assert_eq!(logger_name("/camrl_nav"), "camrl_nav");
        assert_eq!(logger_name("/robot1/camrl_nav"), "robot1.camrl_nav");
    }
}
