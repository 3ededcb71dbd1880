//! Metrics over a test set, and the JSON summary other tools read.

use super::episode::EpisodeRecord;
use super::events::Outcome;
use serde::{Deserialize, Serialize};

/// Aggregate metrics of a set of episodes (the paper's SR, CR, TO, μT, μD plus CrowdNav's
/// discomfort frequency and a minimum separation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Episodes counted (`episode_count` in JSON: a report's `episodes` key holds the records).
    pub episode_count: usize,
    /// Fraction of episodes that reached the goal.
    pub success_rate: f64,
    /// Fraction that ended in a collision.
    pub collision_rate: f64,
    /// Fraction that ran out of time.
    pub timeout_rate: f64,
    /// Mean time to goal over successful episodes, s (`None` without any).
    pub mean_time: Option<f64>,
    /// Mean path length over successful episodes, m (`None` without any).
    pub mean_path_length: Option<f64>,
    /// Steps within the discomfort distance over all steps (CrowdNav's "frequency in danger").
    pub discomfort_frequency: f64,
    /// Smallest robot–human surface distance over all episodes, m (`None` without humans).
    pub min_separation: Option<f64>,
    /// Mean discounted return over all episodes.
    pub mean_return: f64,
}

impl Metrics {
    /// Computes the metrics of `records`.
    pub fn from_records(records: &[EpisodeRecord]) -> Metrics {
        let n = records.len();
        let frac = |o: Outcome| {
            if n == 0 {
                0.0
            } else {
                records.iter().filter(|r| r.outcome == o).count() as f64 / n as f64
            }
        };
        let succ: Vec<&EpisodeRecord> = records
            .iter()
            .filter(|r| r.outcome == Outcome::Success)
            .collect();
        let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| {
            (!succ.is_empty()).then(|| succ.iter().map(|r| f(r)).sum::<f64>() / succ.len() as f64)
        };
        let steps: usize = records.iter().map(|r| r.steps).sum();
        let disc: usize = records.iter().map(|r| r.discomfort_steps).sum();
        let min_sep = records
            .iter()
            .map(|r| r.min_separation)
            .fold(f64::INFINITY, f64::min);
        Metrics {
            episode_count: n,
            success_rate: frac(Outcome::Success),
            collision_rate: frac(Outcome::Collision),
            timeout_rate: frac(Outcome::Timeout),
            mean_time: mean(&|r| r.time),
            mean_path_length: mean(&|r| r.path_length),
            discomfort_frequency: if steps == 0 {
                0.0
            } else {
                disc as f64 / steps as f64
            },
            min_separation: min_sep.is_finite().then_some(min_sep),
            mean_return: if n == 0 {
                0.0
            } else {
                records.iter().map(|r| r.discounted_return).sum::<f64>() / n as f64
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(
        case: usize,
        outcome: Outcome,
        time: f64,
        len: f64,
        sep: f64,
        disc: usize,
        steps: usize,
    ) -> EpisodeRecord {
        EpisodeRecord {
            case,
            seed: 1000 + case as u64,
            outcome,
            time,
            path_length: len,
            min_separation: sep,
            discomfort_steps: disc,
            steps,
            discounted_return: if outcome == Outcome::Success {
                0.5
            } else {
                -0.1
            },
        }
    }

    #[test]
    fn hand_computed_example() {
        let records = vec![
            rec(0, Outcome::Success, 10.0, 16.0, 0.5, 2, 40),
            rec(1, Outcome::Success, 12.0, 17.0, 0.1, 4, 48),
            rec(2, Outcome::Collision, 3.0, 3.0, -0.05, 1, 12),
            rec(3, Outcome::Timeout, 30.0, 20.0, 0.3, 0, 120),
        ];
        let m = Metrics::from_records(&records);
        assert_eq!(m.episode_count, 4);
        assert_eq!(m.success_rate, 0.5);
        assert_eq!(m.collision_rate, 0.25);
        assert_eq!(m.timeout_rate, 0.25);
        assert_eq!(m.mean_time, Some(11.0));
        assert_eq!(m.mean_path_length, Some(16.5));
        assert!((m.discomfort_frequency - 7.0 / 220.0).abs() < 1e-12);
        assert_eq!(m.min_separation, Some(-0.05));
        assert!((m.mean_return - (0.5 + 0.5 - 0.1 - 0.1) / 4.0).abs() < 1e-12);
    }

    #[test]
    fn no_success_means_no_mean_time() {
        let m = Metrics::from_records(&[rec(0, Outcome::Collision, 3.0, 3.0, -0.1, 0, 12)]);
        assert_eq!(m.mean_time, None);
        assert_eq!(m.success_rate, 0.0);
        let empty = Metrics::from_records(&[]);
        assert_eq!(empty.episode_count, 0);
        assert_eq!(empty.min_separation, None);
    }
}
