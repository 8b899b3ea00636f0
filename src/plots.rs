//! Figures of a tracking experiment as SVG (plotters' SVG backend: no system library, no
//! font file), after the paper's: the trajectory (Fig 1), pose error per controller
//! (Fig 2), error norms and velocity error norms of all controllers in the same axes, with
//! the hardware logs overlaid when given (Figs 3-4), joint torques, and the per-joint
//! torque standard deviations (Fig 5). Positions in mm, angles in degrees; each legend
//! sits in headroom kept free above the data.

use crate::experiment::{RunLog, Setup};
use crate::paper::HardwareLog;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

const COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// One curve: its legend, its style, its points.
struct Curve {
    name: String,
    style: ShapeStyle,
    points: Vec<(f64, f64)>,
}

fn sim_style(i: usize) -> ShapeStyle {
    COLORS[i % COLORS.len()].stroke_width(1)
}

/// A hardware curve: the simulated column's colour, paler and wider, drawn under it.
fn hw_style(i: usize) -> ShapeStyle {
    COLORS[i % COLORS.len()].mix(0.35).stroke_width(3)
}

/// Keeps at most about 2000 points of a curve (every k-th), so that figures of long runs
/// stay small.
fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let k = points.len().div_ceil(2000).max(1);
    points.into_iter().step_by(k).collect()
}

fn panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    curves: &[Curve],
) -> Result<()> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for c in curves {
        for &(x, y) in &c.points {
            if x.is_finite() && y.is_finite() {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
    }
    if !(x0.is_finite() && x1 > x0) {
        (x0, x1) = (0.0, 1.0);
    }
    if !(y0.is_finite() && y1 > y0) {
        let m = if y0.is_finite() { y0 } else { 0.0 };
        (y0, y1) = (m - 1e-9, m + 1e-9);
    }
    // headroom for the legend: 30 % of the range above the data
    let (lo, hi) = (
        y0 - 0.03 * (y1 - y0),
        y1 + 0.3 * (y1 - y0) + 0.05 * (y1 - y0),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .y_label_formatter(&|v| {
            if v.abs() >= 1e-2 || *v == 0.0 {
                tidy(*v)
            } else {
                format!("{v:.1e}")
            }
        })
        .draw()?;
    for c in curves {
        let style = c.style;
        chart
            .draw_series(LineSeries::new(c.points.iter().copied(), style))?
            .label(c.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

fn time_curve(
    name: String,
    style: ShapeStyle,
    log: &RunLog,
    f: impl Fn(&crate::experiment::Row) -> f64,
) -> Curve {
    Curve {
        name,
        style,
        points: thin(log.rows.iter().map(|r| (r.t, f(r))).collect()),
    }
}

fn hw_curve(
    name: String,
    style: ShapeStyle,
    log: &HardwareLog,
    f: impl Fn(&crate::paper::LogSample) -> f64,
) -> Curve {
    Curve {
        name,
        style,
        points: thin(log.samples.iter().map(|s| (s.t, f(s))).collect()),
    }
}

fn svg(file: &Path, size: (u32, u32)) -> DrawingArea<SVGBackend<'_>, plotters::coord::Shift> {
    SVGBackend::new(file, size).into_drawing_area()
}

/// Norms of all columns in two stacked panels, hardware first (underneath), the first
/// column last (on top, wider): the whole
/// run on the left, `t >= transient` (the window of Table 1) on the right, where the
/// start transient no longer sets the scale.
#[allow(clippy::too_many_arguments)]
fn norm_figure(
    file: &Path,
    logs: &[RunLog],
    hw: &[Option<HardwareLog>],
    titles: [(&str, &str); 2],
    sim: [fn(&crate::experiment::Row) -> f64; 2],
    hard: [fn(&crate::paper::LogSample) -> f64; 2],
    transient: f64,
) -> Result<()> {
    let root = svg(file, (1400, 720));
    root.fill(&WHITE)?;
    let grid = root.split_evenly((2, 2));
    for k in 0..2 {
        let mut curves = Vec::new();
        for (i, (l, h)) in logs.iter().zip(hw).enumerate() {
            if let Some(h) = h {
                curves.push(hw_curve(
                    format!("{} (hardware)", l.name),
                    hw_style(i),
                    h,
                    hard[k],
                ));
            }
        }
        // the first column (coupled, the paper's main one) drawn last and wider, so that
        // a column that coincides with it (decoupled_matched is within 0.06 degrees)
        // cannot hide it
        for i in (1..logs.len()).chain((!logs.is_empty()).then_some(0)) {
            let style = match i {
                0 => sim_style(0).stroke_width(2),
                _ => sim_style(i),
            };
            curves.push(time_curve(logs[i].name.clone(), style, &logs[i], sim[k]));
        }
        panel(&grid[2 * k], titles[k].0, "t (s)", titles[k].1, &curves)?;
        let window: Vec<Curve> = curves
            .into_iter()
            .map(|c| Curve {
                points: c.points.into_iter().filter(|p| p.0 >= transient).collect(),
                ..c
            })
            .collect();
        panel(
            &grid[2 * k + 1],
            &format!("{}, t >= {transient} s", titles[k].0),
            "t (s)",
            titles[k].1,
            &window,
        )?;
    }
    Ok(root.present()?)
}

/// Writes `trajectory.svg`, `pose_error.svg`, `error_norms.svg`, `velocity_error.svg`,
/// `joint_torques.svg` and `torque_std.svg`; `hw` holds the hardware log of each column
/// that has one.
pub fn figures(
    out: &Path,
    setup: &Setup,
    logs: &[RunLog],
    hw: &[Option<HardwareLog>],
    joints: &[String],
) -> Result<()> {
    trajectory_figure(&out.join("trajectory.svg"), setup, logs)?;
    let rows = logs.len().max(1);
    {
        let file = out.join("pose_error.svg");
        let root = svg(&file, (1100, 300 * rows as u32));
        root.fill(&WHITE)?;
        let grid = root.split_evenly((rows, 2));
        let names = ["x", "y", "z"];
        for (i, l) in logs.iter().enumerate() {
            let pos: Vec<Curve> = (0..3)
                .map(|k| time_curve(names[k].into(), sim_style(k), l, |r| 1e3 * r.pos_err[k]))
                .collect();
            let ori: Vec<Curve> = (0..3)
                .map(|k| {
                    time_curve(names[k].into(), sim_style(k), l, |r| {
                        r.orient_err[k].to_degrees()
                    })
                })
                .collect();
            panel(
                &grid[2 * i],
                &format!("{}: position error p_d - p", l.name),
                "t (s)",
                "mm",
                &pos,
            )?;
            panel(
                &grid[2 * i + 1],
                &format!("{}: orientation error (rotation vector of q_d q*)", l.name),
                "t (s)",
                "deg",
                &ori,
            )?;
        }
        root.present()?;
    }
    norm_figure(
        &out.join("error_norms.svg"),
        logs,
        hw,
        [
            ("position error |p_d - p|", "mm"),
            ("orientation error 2 acos|w| of q_d q*", "deg"),
        ],
        [|r| 1e3 * r.e_pos, |r| r.e_orient.to_degrees()],
        [|s| 1e3 * s.errors().0, |s| s.errors().1.to_degrees()],
        setup.config.transient,
    )?;
    norm_figure(
        &out.join("velocity_error.svg"),
        logs,
        hw,
        [
            (
                "linear velocity error |v_d - v| (end-effector point)",
                "mm/s",
            ),
            ("angular velocity error |w_d - w|", "deg/s"),
        ],
        [
            |r| 1e3 * norm3(r.lin_vel_err),
            |r| norm3(r.ang_vel_err).to_degrees(),
        ],
        [
            |s| 1e3 * s.velocity_errors().0,
            |s| s.velocity_errors().1.to_degrees(),
        ],
        setup.config.transient,
    )?;
    {
        let file = out.join("joint_torques.svg");
        let root = svg(&file, (1100, 300 * rows as u32));
        root.fill(&WHITE)?;
        let grid = root.split_evenly((rows, 1));
        for (i, l) in logs.iter().enumerate() {
            let curves: Vec<Curve> = joints
                .iter()
                .enumerate()
                .map(|(j, name)| time_curve(name.clone(), sim_style(j), l, |r| r.tau[j]))
                .collect();
            panel(
                &grid[i],
                &format!("{}: joint torques", l.name),
                "t (s)",
                "N m",
                &curves,
            )?;
        }
        root.present()?;
    }
    torque_std_figure(
        &out.join("torque_std.svg"),
        logs,
        joints,
        setup.config.transient,
    )
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The standard deviation of each joint's torque over `t >= transient`, per column
/// ([`RunLog::stats_for`]).
pub fn torque_std(log: &RunLog, joint: usize, transient: f64) -> f64 {
    log.stats_for(transient).torque_std(joint)
}

/// `torque_std.svg` (the paper's Fig 5): per joint, one bar per column, the standard
/// deviation of its torque over `t >= transient`.
fn torque_std_figure(
    file: &Path,
    logs: &[RunLog],
    joints: &[String],
    transient: f64,
) -> Result<()> {
    let n = joints.len();
    let m = logs.len().max(1);
    let stds: Vec<Vec<f64>> = logs
        .iter()
        .map(|l| (0..n).map(|j| torque_std(l, j, transient)).collect())
        .collect();
    let top = stds.iter().flatten().copied().fold(0.0, f64::max).max(1e-9);
    let root = svg(file, (1100, 500));
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("standard deviation of each joint torque, t >= {transient} s"),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n as f64, 0.0..1.45 * top)?;
    let names = joints.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(2 * n + 1)
        .x_label_formatter(&|x| {
            let j = x.floor() as usize;
            if (x - j as f64 - 0.5).abs() < 1e-6 {
                names.get(j).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("N m")
        .draw()?;
    let w = 0.8 / m as f64;
    for (i, (l, s)) in logs.iter().zip(&stds).enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(s.iter().enumerate().map(|(j, &v)| {
                let x = j as f64 + 0.1 + w * i as f64;
                Rectangle::new([(x, 0.0), (x + w, v)], c.filled())
            }))?
            .label(l.name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(root.present()?)
}

/// `trajectory.svg` (the paper's Fig 1): the desired and actual paths in the x-y plane of
/// the base frame (mm), the line (a point, when it is vertical), and the end effector's y
/// axis at a few instants of the desired motion.
fn trajectory_figure(file: &Path, setup: &Setup, logs: &[RunLog]) -> Result<()> {
    let tr = &setup.trajectory;
    // a turn repeated back and forth draws the same path each period
    let total = if tr.back_and_forth {
        setup.run_time.min(2.0 * tr.duration)
    } else {
        setup.run_time
    };
    let desired: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let p = tr.sample(total * k as f64 / 400.0).pose.translation();
            (1e3 * p.x, 1e3 * p.y)
        })
        .collect();
    let line = tr.line.re; // direction
    let moment = tr.line.du; // p x l
                             // the point of the line nearest the base origin: l x (p x l)
    let c = line.cross(moment);
    let center = (1e3 * c.x, 1e3 * c.y);
    let mut pts: Vec<(f64, f64)> = desired.clone();
    pts.push(center);
    for l in logs {
        pts.extend(l.rows.iter().map(|r| (1e3 * r.p_c[0], 1e3 * r.p_c[1])));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in &pts {
        if x.is_finite() && y.is_finite() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    // equal scales on both axes, with a margin and room for the legend
    let span = (x1 - x0).max(y1 - y0).max(1.0) * 1.25;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let root = svg(file, (800, 800));
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "the trajectory in the x-y plane of the base frame",
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (cx - 0.5 * span)..(cx + 0.5 * span),
            (cy - 0.5 * span)..(cy + 0.6 * span),
        )?;
    chart
        .configure_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .draw()?;
    let black = BLACK.stroke_width(2);
    chart
        .draw_series(LineSeries::new(desired.iter().copied(), black))?
        .label("desired")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], black));
    for (i, l) in logs.iter().enumerate() {
        let st = sim_style(i);
        chart
            .draw_series(LineSeries::new(
                thin(
                    l.rows
                        .iter()
                        .map(|r| (1e3 * r.p_c[0], 1e3 * r.p_c[1]))
                        .collect(),
                ),
                st,
            ))?
            .label(l.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], st));
    }
    // the line, and the y axis of the desired pose at five instants, drawn as far as the line
    let red = RGBColor(200, 0, 0);
    chart
        .draw_series([Cross::new(center, 6, red.stroke_width(2))])?
        .label("the line (vertical)")
        .legend(move |(x, y)| Cross::new((x + 8, y), 5, red.stroke_width(2)));
    let grey = RGBColor(110, 110, 110).stroke_width(1);
    for k in 0..=4 {
        let d = tr.sample(tr.duration * k as f64 / 4.0);
        let p = d.pose.translation();
        let y = d.pose.rotation_matrix().col(1);
        let to_line = ((c.x - p.x).powi(2) + (c.y - p.y).powi(2)).sqrt();
        let end = (1e3 * (p.x + to_line * y.x), 1e3 * (p.y + to_line * y.y));
        chart.draw_series([PathElement::new(vec![(1e3 * p.x, 1e3 * p.y), end], grey)])?;
        chart.draw_series([Circle::new((1e3 * p.x, 1e3 * p.y), 3, BLACK.filled())])?;
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(root.present()?)
}

/// The legend of a chart, on a white box, where `pos` says (kept free of data by the
/// caller's headroom).
fn legend<'a, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    pos: SeriesLabelPosition,
) -> Result<()>
where
    X: Ranged,
    Y: Ranged,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A tick label: up to three decimals, trailing zeros dropped.
fn tidy(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// `sweep.svg`: each law's trade-off curve, RMSE orientation (degrees) against RMSE
/// position (mm) on log axes, one marker per stiffness at which the run stayed stable,
/// labelled with its Kp; the legend sits in headroom kept free above the data.
pub fn sweep_figure(
    file: &Path,
    curves: &[(&'static crate::laws::Law, Vec<crate::sweep::SweepPoint>)],
    zeta: f64,
) -> Result<()> {
    // per law: (name, [(position mm, orientation deg, Kp)])
    type Curve = (String, Vec<(f64, f64, f64)>);
    let pts: Vec<Curve> = curves
        .iter()
        .map(|(l, v)| {
            let p = v
                .iter()
                .filter(|p| p.stable())
                .filter_map(|p| {
                    let s = p.result.as_ref().ok()?;
                    Some((1e3 * s.rmse_pos_m, s.rmse_orient_rad.to_degrees(), p.kp))
                })
                .filter(|(x, y, _)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
                .collect();
            (l.form.key().to_string(), p)
        })
        .collect();
    let all = pts.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(x, y, _) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !(x0.is_finite() && x1 > x0) {
        (x0, x1) = (0.1, 10.0);
    }
    if !(y0.is_finite() && y1 > y0) {
        (y0, y1) = (0.1, 10.0);
    }
    let root = SVGBackend::new(file, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("trade-off of each law over Kp, damping ratio {zeta:.3} (t >= transient)"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            ((0.8 * x0).min(1.0)..1.25 * x1).log_scale(),
            (0.8 * y0..2.5 * y1).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("RMSE position (mm)")
        .y_desc("RMSE orientation (deg)")
        .x_labels(20)
        .y_labels(20)
        .x_label_formatter(&|v| tidy(*v))
        .y_label_formatter(&|v| tidy(*v))
        .draw()?;
    for (i, (name, p)) in pts.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        // the first curve wide and pale, so that a curve drawn over it stays visible
        let style = if i == 0 {
            c.mix(0.45).stroke_width(7)
        } else {
            c.stroke_width(2)
        };
        chart
            .draw_series(LineSeries::new(p.iter().map(|&(x, y, _)| (x, y)), style))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        chart.draw_series(
            p.iter()
                .map(|&(x, y, _)| Circle::new((x, y), 3, c.filled())),
        )?;
        if i == 0 {
            chart.draw_series(p.iter().map(|&(x, y, kp)| {
                Text::new(
                    format!("Kp {kp:.0}"),
                    (x, y),
                    ("sans-serif", 11).into_font(),
                )
            }))?;
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// `bound_sweep.svg`: per motion time, RMSE orientation (degrees) against the effort
/// scale, both on log axes, one line per law and bound mode (clipped thin and pale,
/// bounded wide); a run that went unstable has no point.
pub fn bound_sweep_figure(
    file: &Path,
    points: &[crate::bound_sweep::BoundPoint],
    durations: &[f64],
) -> Result<()> {
    let root = SVGBackend::new(file, (1100, 820)).into_drawing_area();
    root.fill(&WHITE)?;
    let cols = 2;
    let rows = durations.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let ys = points
        .iter()
        .filter(|p| p.stable())
        .filter_map(|p| p.result.as_ref().ok())
        .map(|s| s.rmse_orient_rad.to_degrees())
        .filter(|y| y.is_finite() && *y > 0.0);
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let (y0, y1) = if y0.is_finite() && y1 > y0 {
        (0.8 * y0, 3.0 * y1)
    } else {
        (0.01, 10.0)
    };
    let xs = points.iter().map(|p| p.effort_scale);
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (x0, x1) = if x0.is_finite() && x1 > x0 {
        (0.9 * x0, 1.1 * x1)
    } else {
        (0.1, 1.1)
    };
    // the bound modes the points have: clipped, and each rule of the bounded law
    let mut modes: Vec<Option<udq_runtime::control::Keep>> = vec![];
    for p in points {
        if !modes.contains(&p.keep) {
            modes.push(p.keep);
        }
    }
    for (area, &d) in areas.iter().zip(durations) {
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("turn over {d} s: RMSE orientation vs effort limit scale"),
                ("sans-serif", 15),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("effort limit scale")
            .y_desc("RMSE orientation (deg)")
            .x_label_formatter(&|v| tidy(*v))
            .y_label_formatter(&|v| tidy(*v))
            .draw()?;
        let mut i = 0;
        for law in crate::laws::bound_swept() {
            for &mode in &modes {
                let c = COLORS[i % COLORS.len()];
                i += 1;
                let mut pts: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| p.duration == d && p.law.key == law.key && p.keep == mode)
                    .filter(|p| p.stable())
                    .filter_map(|p| {
                        let s = p.result.as_ref().ok()?;
                        Some((p.effort_scale, s.rmse_orient_rad.to_degrees()))
                    })
                    .filter(|(_, y)| y.is_finite() && *y > 0.0)
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let style = if mode.is_some() {
                    c.stroke_width(3)
                } else {
                    c.mix(0.6).stroke_width(1)
                };
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), style))?
                    .label(format!(
                        "{} {}",
                        law.form.key(),
                        crate::bound_sweep::mode_name(mode)
                    ))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                    });
                chart.draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 3, c.filled())))?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    }
    root.present()?;
    Ok(())
}
