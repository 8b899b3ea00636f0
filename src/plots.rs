//! Figures of a tracking experiment as SVG (plotters' SVG backend: no system library, no
//! font file), one per figure of the paper (Figs 2-5): pose error, velocity error, error
//! norms and joint torques, one panel per controller.

use crate::experiment::RunLog;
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

type Series<'a> = Vec<(String, Vec<(f64, f64)>)>;

fn panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    title: &str,
    ylabel: &str,
    series: &Series,
) -> Result<(), String> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (_, s) in series {
        for &(x, y) in s {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0.is_nan() || x0 >= x1 {
        x1 = x0 + 1.0;
    }
    if y0.is_nan() || y0 >= y1 {
        y0 -= 1e-9;
        y1 += 1e-9;
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(ylabel)
        .y_label_formatter(&|v| format!("{v:.2e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (name, s)) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn components(
    log: &RunLog,
    f: impl Fn(&crate::experiment::Row) -> [f64; 3],
    names: [&str; 3],
) -> Series<'static> {
    (0..3)
        .map(|k| {
            (
                names[k].to_string(),
                log.rows.iter().map(|r| (r.t, f(r)[k])).collect(),
            )
        })
        .collect()
}

/// Writes `pose_error.svg`, `velocity_error.svg`, `error_norms.svg`, `joint_torques.svg`.
pub fn figures(out: &Path, logs: &[RunLog], joints: &[String]) -> Result<(), String> {
    let rows = logs.len().max(1);
    let size = (1100u32, 330 * rows as u32);
    type Pick = fn(&crate::experiment::Row) -> [f64; 3];
    type Panel<'a> = (&'a str, &'a str, Pick);
    let two_column: [(&str, [Panel; 2]); 2] = [
        (
            "pose_error.svg",
            [
                ("position error p_d - p", "m", |r| r.pos_err),
                (
                    "orientation error (rotation vector of q_d q*)",
                    "rad",
                    |r| r.orient_err,
                ),
            ],
        ),
        (
            "velocity_error.svg",
            [
                ("linear velocity error", "m/s", |r| r.lin_vel_err),
                ("angular velocity error", "rad/s", |r| r.ang_vel_err),
            ],
        ),
    ];
    for (name, panels) in two_column {
        let file = out.join(name);
        let root = SVGBackend::new(&file, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let grid = root.split_evenly((rows, 2));
        for (i, l) in logs.iter().enumerate() {
            for (k, (title, unit, pick)) in panels.iter().enumerate() {
                panel(
                    &grid[2 * i + k],
                    &format!("{}: {title}", l.name),
                    unit,
                    &components(l, pick, ["x", "y", "z"]),
                )?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    let file = out.join("error_norms.svg");
    {
        let root = SVGBackend::new(&file, (1100, 660)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let grid = root.split_evenly((2, 1));
        let pos: Series = logs
            .iter()
            .map(|l| {
                (
                    l.name.clone(),
                    l.rows.iter().map(|r| (r.t, r.e_pos)).collect(),
                )
            })
            .collect();
        let ori: Series = logs
            .iter()
            .map(|l| {
                (
                    l.name.clone(),
                    l.rows.iter().map(|r| (r.t, r.e_orient)).collect(),
                )
            })
            .collect();
        panel(&grid[0], "position error |p_d - p|", "m", &pos)?;
        panel(
            &grid[1],
            "orientation error 2 acos|w| of q_d q*",
            "rad",
            &ori,
        )?;
        root.present().map_err(|e| e.to_string())?;
    }
    let file = out.join("joint_torques.svg");
    {
        let root = SVGBackend::new(&file, (1100, 330 * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let grid = root.split_evenly((rows, 1));
        for (i, l) in logs.iter().enumerate() {
            let s: Series = joints
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    (
                        name.clone(),
                        l.rows.iter().map(|r| (r.t, r.tau[j])).collect(),
                    )
                })
                .collect();
            panel(&grid[i], &format!("{}: joint torques", l.name), "N m", &s)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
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
    curves: &[(crate::sweep::SweepLaw, Vec<crate::sweep::SweepPoint>)],
    zeta: f64,
) -> Result<(), String> {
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
            (l.key().to_string(), p)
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
    root.fill(&WHITE).map_err(|e| e.to_string())?;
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
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("RMSE position (mm)")
        .y_desc("RMSE orientation (deg)")
        .x_labels(20)
        .y_labels(20)
        .x_label_formatter(&|v| tidy(*v))
        .y_label_formatter(&|v| tidy(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (name, p)) in pts.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        // the first curve wide and pale, so that a curve drawn over it stays visible
        let style = if i == 0 {
            c.mix(0.45).stroke_width(7)
        } else {
            c.stroke_width(2)
        };
        chart
            .draw_series(LineSeries::new(p.iter().map(|&(x, y, _)| (x, y)), style))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        chart
            .draw_series(
                p.iter()
                    .map(|&(x, y, _)| Circle::new((x, y), 3, c.filled())),
            )
            .map_err(|e| e.to_string())?;
        if i == 0 {
            chart
                .draw_series(p.iter().map(|&(x, y, kp)| {
                    Text::new(
                        format!("Kp {kp:.0}"),
                        (x, y),
                        ("sans-serif", 11).into_font(),
                    )
                }))
                .map_err(|e| e.to_string())?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
