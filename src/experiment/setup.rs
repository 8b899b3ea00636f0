//! From a configuration and a model to a resolved experiment: the trajectory, the
//! start configuration by inverse kinematics.

use super::*;
use anyhow::{anyhow, bail, Context, Result};

/// A fully resolved experiment for one robot.
#[derive(Clone, Debug)]
pub struct Setup {
    pub robot: String,
    pub model: ChainModel,
    pub trajectory: ScrewTrajectory,
    pub hold: f64,
    /// Total simulated time (s): `duration + hold`, or the configured `run_time`.
    pub run_time: f64,
    /// Joint angles on the trajectory's start pose.
    pub q_start_on_path: Vec<f64>,
    /// Where the robot actually starts (with the offset, if any).
    pub q_start: Vec<f64>,
    pub config: ExperimentConfig,
}

fn smallest_singular_value(kd: &mut dyn Kinodynamics, q: &[f64]) -> f64 {
    let mut j = vec![0.0; 6 * kd.dof()];
    match kd.jacobian(q, &mut j) {
        Ok(()) => sigma_min_of(&j),
        Err(_) => 0.0,
    }
}

/// A default trajectory for any arm, derived from its reachable workspace: among 300
/// seeded random configurations (joint ranges shrunk by 20 %), the best-conditioned one
/// (largest smallest singular value of the Jacobian) whose tip is above the base and from
/// which the quarter turn stays reachable; the line is vertical, 0.2 m from the tip along
/// the tip axis that is most horizontal (so that axis points at the line).
pub fn derived_defaults(model: &ChainModel) -> Result<TrajectoryConfig> {
    let mut kd = GenericChain::new(model.clone());
    let n = model.dof();
    let mut rng = Rng::new(7);
    let mut candidates: Vec<(f64, Vec<f64>)> = (0..300)
        .map(|_| {
            let q: Vec<f64> = model
                .joints
                .iter()
                .map(|j| {
                    let (lo, hi) = match j.kind {
                        JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                        _ => (j.limits.lower, j.limits.upper),
                    };
                    let (lo, hi) = (
                        lo.max(-2.0 * std::f64::consts::PI),
                        hi.min(2.0 * std::f64::consts::PI),
                    );
                    let mid = 0.5 * (lo + hi);
                    mid + 0.8 * (hi - lo) * (rng.uniform() - 0.5)
                })
                .collect();
            (smallest_singular_value(&mut kd, &q), q)
        })
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, q) in candidates.into_iter().take(40) {
        let Ok(x) = kd.fk(&q) else { continue };
        let p = x.translation();
        if p.z < 0.0 {
            continue;
        }
        let r = x.rotation_matrix();
        let (axis, horiz) = (0..3)
            .map(|c| (c, (r.m[0][c].powi(2) + r.m[1][c].powi(2)).sqrt()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if horiz < 0.5 {
            continue;
        }
        let h = Vec3::new(r.m[0][axis] / horiz, r.m[1][axis] / horiz, 0.0);
        let c = p + h.scale(0.2);
        let cfg = TrajectoryConfig {
            line_point: Some([c.x, c.y, 0.0]),
            line_direction: Some([0.0, 0.0, 1.0]),
            start_position: Some(p.to_array()),
            start_rotation: Some(r.m),
            seed: Some(q.clone()),
            angle: Some(std::f64::consts::FRAC_PI_2),
            duration: Some(18.0),
            hold: Some(2.0),
            ..Default::default()
        };
        let Ok(traj) = trajectory_from(&cfg) else {
            continue;
        };
        let mut seed = q.clone();
        let ok = (0..=8).all(|k| {
            let des = traj.sample(traj.duration * k as f64 / 8.0);
            match solve_ik(&mut kd, &des.pose, &seed, 1e-9) {
                Ok(qs) => {
                    let ok = smallest_singular_value(&mut kd, &qs) > 0.02;
                    seed = qs;
                    ok
                }
                Err(_) => false,
            }
        });
        if ok && n > 0 {
            return Ok(cfg);
        }
    }
    Err(anyhow!("no well-conditioned start pose with a reachable quarter turn found; give the trajectory in a config file"))
}

fn rotation_from_matrix(what: &str, m: [[f64; 3]; 3]) -> Result<Quat<f64>> {
    let rot = Quat::from_rotation_matrix(&Mat3 { m });
    // the matrix must be a rotation
    let back = rot.to_rotation_matrix();
    let dev = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| (back.m[i][j] - m[i][j]).abs())
        .fold(0.0, f64::max);
    if dev.is_nan() || dev >= 1e-6 {
        return Err(anyhow!(
            "{what} is not a rotation matrix (off by {dev:.1e})"
        ));
    }
    Ok(rot)
}

/// A unit quaternion `(w, x, y, z)` given to 6 digits or so: its norm must be 1 within
/// 1e-4 (then it is normalised).
fn rotation_from_quaternion(what: &str, q: [f64; 4]) -> Result<Quat<f64>> {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-4 {
        return Err(anyhow!(
            "{what} must be a unit quaternion (w, x, y, z); its norm is {norm}"
        ));
    }
    Ok(Quat::new(
        q[0] / norm,
        q[1] / norm,
        q[2] / norm,
        q[3] / norm,
    ))
}

fn trajectory_from(cfg: &TrajectoryConfig) -> Result<ScrewTrajectory> {
    let (Some(lp), Some(ld), Some(sp)) = (cfg.line_point, cfg.line_direction, cfg.start_position)
    else {
        bail!(
            "the trajectory needs line_point, line_direction, start_position and start_rotation (or start_quaternion)"
        );
    };
    let rot = match (cfg.start_rotation, cfg.start_quaternion) {
        (Some(_), Some(_)) => {
            return Err(anyhow!("give start_rotation or start_quaternion, not both"));
        }
        (Some(sr), None) => rotation_from_matrix("start_rotation", sr)?,
        (None, Some(q)) => rotation_from_quaternion("start_quaternion", q)?,
        (None, None) => {
            return Err(anyhow!(
                "the trajectory needs start_rotation or start_quaternion"
            ));
        }
    };
    let start = UnitDualQuat::from_rotation_translation(rot, Vec3::from_f64(sp));
    Ok(ScrewTrajectory::new(
        Vec3::from_f64(lp),
        Vec3::from_f64(ld),
        start,
        cfg.angle.unwrap_or(std::f64::consts::FRAC_PI_2),
        cfg.duration.unwrap_or(18.0),
    )?)
}

/// Fills the missing trajectory fields with the robot's defaults, solves the start
/// configuration, and checks the rates.
pub fn setup(robot: &str, model: ChainModel, config: ExperimentConfig) -> Result<Setup> {
    if let Some(r) = &config.robot {
        if r != robot {
            return Err(anyhow!(
                "the experiment is written for robot '{r}', not '{robot}'"
            ));
        }
    }
    config.control.check()?;
    let t = &config.trajectory;
    let defaults = if t.line_point.is_some()
        && t.line_direction.is_some()
        && t.start_position.is_some()
        && (t.start_rotation.is_some() || t.start_quaternion.is_some())
    {
        TrajectoryConfig::default()
    } else {
        derived_defaults(&model)?
    };
    let t = &config.trajectory;
    let merged = TrajectoryConfig {
        line_point: t.line_point.or(defaults.line_point),
        line_direction: t.line_direction.or(defaults.line_direction),
        start_position: t.start_position.or(defaults.start_position),
        start_rotation: t.start_rotation.or(if t.start_quaternion.is_some() {
            None
        } else {
            defaults.start_rotation
        }),
        start_quaternion: t.start_quaternion.or(defaults.start_quaternion),
        seed: t.seed.clone().or(defaults.seed),
        angle: t.angle.or(defaults.angle),
        duration: t.duration.or(defaults.duration),
        hold: t.hold.or(defaults.hold),
        run_time: t.run_time,
        start_offset: t.start_offset.or(defaults.start_offset),
        robot_start_position: t.robot_start_position,
        robot_start_quaternion: t.robot_start_quaternion,
    };
    for (what, v) in [
        ("control_rate", config.control_rate),
        ("sim_rate", config.sim_rate),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(anyhow!("{what} must be a positive number, not {v}"));
        }
    }
    let ratio = config.sim_rate / config.control_rate;
    if (ratio - ratio.round()).abs() > 1e-9 || ratio < 1.0 {
        return Err(anyhow!(
            "sim_rate ({}) must be a whole multiple of control_rate ({})",
            config.sim_rate,
            config.control_rate
        ));
    }
    let mut trajectory = trajectory_from(&merged)?;
    let hold = merged.hold.unwrap_or(2.0);
    if !(hold.is_finite() && hold >= 0.0) {
        return Err(anyhow!("hold must be a non-negative number, not {hold}"));
    }
    let run_time = match merged.run_time {
        None => trajectory.duration + hold,
        Some(r) if r.is_finite() && r > 0.0 => {
            if r > trajectory.duration + hold {
                trajectory = trajectory.repeated();
            }
            r
        }
        Some(r) => return Err(anyhow!("run_time must be a positive number, not {r}")),
    };
    let n = model.dof();
    let seed = merged.seed.clone().unwrap_or_else(|| vec![0.0; n]);
    if seed.len() != n {
        return Err(anyhow!(
            "the IK seed has {} entries for {n} joints",
            seed.len()
        ));
    }
    let mut kd = GenericChain::new(model.clone());
    let q_on = solve_ik(&mut kd, &trajectory.start, &seed, 1e-12)?;
    let robot_start = match (merged.robot_start_position, merged.robot_start_quaternion) {
        (Some(p), Some(q)) => Some(UnitDualQuat::from_rotation_translation(
            rotation_from_quaternion("robot_start_quaternion", q)?,
            Vec3::from_f64(p),
        )),
        (None, None) => None,
        _ => {
            bail!("give both robot_start_position and robot_start_quaternion, or neither")
        }
    };
    let q_start = match (robot_start, merged.start_offset) {
        (Some(_), Some(off)) if off.iter().any(|v| *v != 0.0) => {
            return Err(anyhow!("give robot_start_* or start_offset, not both"));
        }
        (Some(x), _) => solve_ik(&mut kd, &x, &q_on, 1e-12).context("robot start pose")?,
        (None, Some(off)) if off.iter().any(|v| *v != 0.0) => {
            let x0 = trajectory.start;
            let moved = UnitDualQuat::from_rotation_translation(
                x0.rotation(),
                x0.translation() + Vec3::from_f64(off),
            );
            solve_ik(&mut kd, &moved, &q_on, 1e-12).context("start offset")?
        }
        (None, _) => q_on.clone(),
    };
    Ok(Setup {
        robot: robot.to_string(),
        model,
        trajectory,
        hold,
        run_time,
        q_start_on_path: q_on,
        q_start,
        config: ExperimentConfig {
            trajectory: merged,
            ..config
        },
    })
}
