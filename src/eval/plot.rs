//! Trajectory plots in the style of the paper's Fig. 5: every agent's path, discs at regular
//! times, humans numbered at a south-west offset of 0.3 m, the robot and its goal.

use super::EvalError;
use crate::sim::Trajectory;
use plotters::prelude::*;
use std::path::Path;

/// Draws `traj` into a PNG at `path` with `title` on top. Discs are drawn every `every` steps.
pub fn plot_trajectory(
    traj: &Trajectory,
    title: &str,
    path: &Path,
    every: usize,
) -> Result<(), EvalError> {
    let err = |e: String| EvalError::Plot {
        path: path.display().to_string(),
        reason: e,
    };
    let every = every.max(1);
    // Bounds over every position, padded by a metre, square aspect.
    let mut lo = (f64::INFINITY, f64::INFINITY);
    let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let all = traj
        .robot
        .iter()
        .chain(traj.humans.iter().flatten())
        .chain(std::iter::once(&traj.robot_goal));
    for p in all {
        lo = (lo.0.min(p.x), lo.1.min(p.y));
        hi = (hi.0.max(p.x), hi.1.max(p.y));
    }
    if !(lo.0.is_finite() && hi.0.is_finite()) {
        return Err(err("trajectory has no finite positions".into()));
    }
    let half = ((hi.0 - lo.0).max(hi.1 - lo.1) / 2.0 + 1.0).max(2.0);
    let c = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);

    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(45)
        .build_cartesian_2d((c.0 - half)..(c.0 + half), (c.1 - half)..(c.1 + half))
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| err(e.to_string()))?;

    // Pixels per metre, to draw discs at their true radius.
    let px_per_m = 830.0 / (2.0 * half);
    let n_humans = traj.human_radii.len();
    for h in 0..n_humans {
        let color = Palette99::pick(h).to_rgba();
        let pts: Vec<(f64, f64)> = traj.humans.iter().map(|s| (s[h].x, s[h].y)).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?;
        let r_px = (traj.human_radii[h] * px_per_m).round().max(2.0) as i32;
        chart
            .draw_series(
                pts.iter()
                    .step_by(every)
                    .map(|&p| Circle::new(p, r_px, color.mix(0.35).stroke_width(1))),
            )
            .map_err(|e| err(e.to_string()))?;
        if let Some(&(x, y)) = pts.first() {
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{h}"),
                    (x - 0.3, y - 0.3),
                    ("sans-serif", 16),
                )))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    let robot: Vec<(f64, f64)> = traj.robot.iter().map(|p| (p.x, p.y)).collect();
    chart
        .draw_series(LineSeries::new(robot.clone(), BLACK.stroke_width(3)))
        .map_err(|e| err(e.to_string()))?
        .label("robot")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
    let r_px = (traj.robot_radius * px_per_m).round().max(2.0) as i32;
    chart
        .draw_series(
            robot
                .iter()
                .step_by(every)
                .map(|&p| Circle::new(p, r_px, RGBColor(230, 160, 0).filled())),
        )
        .map_err(|e| err(e.to_string()))?;
    // Time labels on the robot's discs.
    chart
        .draw_series(
            robot
                .iter()
                .enumerate()
                .step_by(every * 2)
                .skip(1)
                .map(|(i, &(x, y))| {
                    Text::new(
                        format!("{:.0}s", i as f64 * traj.time_step),
                        (x + 0.35, y),
                        ("sans-serif", 13),
                    )
                }),
        )
        .map_err(|e| err(e.to_string()))?;
    let g = (traj.robot_goal.x, traj.robot_goal.y);
    chart
        .draw_series(std::iter::once(Cross::new(g, 10, RED.stroke_width(3))))
        .map_err(|e| err(e.to_string()))?
        .label("goal")
        .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// One line of a [`plot_curves`] panel.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of a line (for sparse points such as validations).
    pub markers: bool,
}

/// One panel of a [`plot_curves`] figure.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Draws panels stacked vertically into a PNG (learning curves).
pub fn plot_curves(panels: &[Panel], path: &Path) -> Result<(), EvalError> {
    let err = |e: String| EvalError::Plot {
        path: path.display().to_string(),
        reason: e,
    };
    if panels.is_empty() {
        return Err(err("nothing to plot".into()));
    }
    let root = BitMapBackend::new(path, (1000, 320 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (area, panel) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        let pts = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !x0.is_finite() {
            continue;
        }
        if x1 - x0 < 1e-9 {
            x1 = x0 + 1.0;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (i, s) in panel.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let legend_color = color;
            if s.markers {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| err(e.to_string()))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, legend_color.filled()));
            } else {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| err(e.to_string()))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], legend_color.stroke_width(2))
                    });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
