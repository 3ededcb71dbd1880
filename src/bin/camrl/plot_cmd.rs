//! `camrl plot`: learning curves of a training run (from its `log.csv`) as a PNG.

use anyhow::{Context, Result};
use camrl::eval::{plot_curves, Panel, Series};
use camrl::train::{read_log, LogRow};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `camrl plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// The run's `log.csv` (or its run directory).
    log: PathBuf,
    /// Output PNG (default: `curves.png` beside the log).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Window of the moving averages, episodes.
    #[arg(long, default_value_t = 100)]
    window: usize,
}

/// Runs `camrl plot`.
pub fn run(a: PlotArgs) -> Result<()> {
    let log = if a.log.is_dir() {
        a.log.join("log.csv")
    } else {
        a.log.clone()
    };
    let rows = read_log(&log)?;
    let out = a.out.unwrap_or_else(|| log.with_file_name("curves.png"));
    let panels = panels(&rows, a.window.max(1));
    plot_curves(&panels, &out).with_context(|| format!("plotting {}", log.display()))?;
    println!("learning curves written to {}", out.display());
    Ok(())
}

fn moving_average(
    rows: &[&LogRow],
    f: impl Fn(&LogRow) -> Option<f64>,
    window: usize,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut buf = std::collections::VecDeque::new();
    let mut sum = 0.0;
    for r in rows {
        if let Some(v) = f(r) {
            buf.push_back(v);
            sum += v;
            if buf.len() > window {
                sum -= buf.pop_front().unwrap_or(0.0);
            }
            out.push((r.episode as f64, sum / buf.len() as f64));
        }
    }
    out
}

fn panels(rows: &[LogRow], w: usize) -> Vec<Panel> {
    let rl: Vec<&LogRow> = rows.iter().filter(|r| r.phase == "rl").collect();
    let val: Vec<&LogRow> = rows.iter().filter(|r| r.phase == "val").collect();
    let il: Vec<&LogRow> = rows.iter().filter(|r| r.phase == "il_epoch").collect();
    let points = |rs: &[&LogRow], f: &dyn Fn(&LogRow) -> Option<f64>| -> Vec<(f64, f64)> {
        rs.iter()
            .filter_map(|r| f(r).map(|v| (r.episode as f64, v)))
            .collect()
    };
    let mut panels = vec![];
    if !rl.is_empty() || !val.is_empty() {
        panels.push(Panel {
            title: format!("RL outcomes (moving average over {w} episodes) and validation"),
            x_label: "RL episode".into(),
            y_label: "rate".into(),
            series: vec![
                Series {
                    label: "success".into(),
                    points: moving_average(&rl, |r| r.success, w),
                    markers: false,
                },
                Series {
                    label: "collision".into(),
                    points: moving_average(&rl, |r| r.collision, w),
                    markers: false,
                },
                Series {
                    label: "timeout".into(),
                    points: moving_average(&rl, |r| r.timeout, w),
                    markers: false,
                },
                Series {
                    label: "validation success".into(),
                    points: points(&val, &|r| r.success),
                    markers: true,
                },
            ],
        });
        panels.push(Panel {
            title: "RL: discounted return and TD loss".into(),
            x_label: "RL episode".into(),
            y_label: "value".into(),
            series: vec![
                Series {
                    label: "return".into(),
                    points: moving_average(&rl, |r| r.reward, w),
                    markers: false,
                },
                Series {
                    label: "loss ×10".into(),
                    points: moving_average(&rl, |r| r.loss.map(|l| l * 10.0), w),
                    markers: false,
                },
            ],
        });
    }
    if !il.is_empty() {
        panels.push(Panel {
            title: "Imitation: value MSE per epoch".into(),
            x_label: "epoch".into(),
            y_label: "MSE".into(),
            series: vec![Series {
                label: "loss".into(),
                points: points(&il, &|r| r.loss),
                markers: false,
            }],
        });
    }
    panels
}
