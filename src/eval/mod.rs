//! Layer `eval`: running fixed test sets, reports (table and JSON), paired statistics and plots.
//!
//! Data flow: an [`EvalSpec`] and a policy factory go into [`evaluate`], which runs the cases in
//! parallel and returns an [`EvalReport`]; [`metrics_table`] renders reports, and
//! [`plot_trajectory`] draws one episode as the paper's Fig. 5.

mod compare;
mod plot;
mod report;
mod runner;
mod wilcoxon;

pub use compare::{
    check_pairing, compare_reports, paired_samples, read_report, CompareError, Comparison,
    ComparisonTable, MetricTest, PairedMetric,
};
pub use plot::{plot_curves, plot_trajectory, Panel, Series};
pub use report::{metrics_table, EvalReport};
pub use runner::{evaluate, parse_phase, EvalSpec, PolicyFactory};
pub use wilcoxon::{
    normal_cdf, wilcoxon, wilcoxon_differences, Alternative, PValueMethod, WilcoxonError,
    WilcoxonMethod, WilcoxonOptions, WilcoxonResult,
};

/// Errors of the evaluation layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The configuration is invalid.
    #[error("invalid evaluation configuration: {0}")]
    Config(String),
    /// A policy could not be built.
    #[error("could not build the policy: {0}")]
    Policy(String),
    /// An episode failed.
    #[error("case {case} (seed {seed}) failed: {reason}")]
    Episode {
        /// Case index.
        case: usize,
        /// Its seed.
        seed: u64,
        /// What went wrong.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// Drawing a plot failed.
    #[error("plot {path}: {reason}")]
    Plot {
        /// The output file.
        path: String,
        /// What went wrong.
        reason: String,
    },
}
