//! Criterion benchmarks: every function of the table (`FUNCTIONS`) on every generated
//! robot, generic vs generated, with ids `FUNCTION/ROBOT/PATH` (`cargo bench --
//! rnea/baxter_right` picks one), plus a whole controller tick (`control_tick`, and the tick
//! without its kinematics and RNEA calls, `control_tick/ROBOT/PATH-replay/LAW`).
//!
//! Inputs: 1000 fixed-seed random states within the joint limits, cycled through, as in
//! the C++ peers (../shared/peers). Everything goes through the `Kinodynamics` interface
//! (argument checks included), so the figures are the ones callers get.
//!
//! At the end, a `warning:` line for every function (and the coupled ticks) where this
//! run's generated median is not below the generic one.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use udq::cases::CaseInput;
use udq::runtime::control::{Desired, Redundancy, ResolvedAcceleration, TaskLaw, TorqueBound};
use udq::runtime::sim::{random_configuration, Rng};
use udq::runtime::{EvalError, FunctionId, GenericChain, Kinodynamics, UnitDualQuat, FUNCTIONS};

fn inputs(kd: &dyn Kinodynamics, count: usize) -> Vec<CaseInput> {
    let n = kd.dof();
    let mut rng = Rng::new(0x5EED);
    (0..count)
        .map(|_| CaseInput {
            q: random_configuration(kd, &mut rng),
            qd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
            qdd: (0..n).map(|_| rng.range(-1.0, 1.0)).collect(),
            tau_in: (0..n).map(|_| rng.range(-5.0, 5.0)).collect(),
        })
        .collect()
}

/// Every function of the table ([`FUNCTIONS`]), through `Kinodynamics::eval`.
fn bench_robot(c: &mut Criterion, robot: &str, path: &str, kd: &mut dyn Kinodynamics) {
    let n = kd.dof();
    let inp = inputs(kd, 1000);
    for f in &FUNCTIONS {
        let args: Vec<Vec<&[f64]>> = inp
            .iter()
            .map(|c| f.inputs.iter().map(|&k| c.get(k)).collect())
            .collect();
        let mut bufs: Vec<Vec<f64>> = f.output_buffers(n);
        let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
        let mut k = 0usize;
        c.bench_function(&format!("{}/{robot}/{path}", f.name), |b| {
            b.iter(|| {
                k = (k + 1) % 1000;
                kd.eval(f.id, black_box(&args[k]), &mut outs).unwrap();
                black_box(&outs);
            })
        });
    }
}

/// The states a controller tick is benchmarked on: 200 joint states near the start
/// posture, each with a desired sample of the trajectory.
fn tick_states(setup: &udq::experiment::Setup) -> Vec<(Vec<f64>, Vec<f64>, Desired)> {
    (0..200)
        .map(|k| {
            let t = 0.09 * k as f64;
            let q: Vec<f64> = setup
                .q_start_on_path
                .iter()
                .enumerate()
                .map(|(i, v)| v + 0.05 * ((k + i) as f64).sin())
                .collect();
            let qd: Vec<f64> = (0..q.len())
                .map(|i| 0.1 * ((k * 3 + i) as f64).cos())
                .collect();
            (q, qd, setup.trajectory.sample(t))
        })
        .collect()
}

/// A [`Kinodynamics`] that returns the stored `kinematics` and `rnea` results of state
/// `cur` in place of computing them (its typed `kinematics` and `rnea` override `eval`,
/// which the controller does not call): a tick on it costs what the tick adds to those two
/// calls (the law, the damped least-squares solve, the null-space term, the checks and
/// the clipping).
#[derive(Clone)]
struct Replay<K> {
    inner: K,
    cur: usize,
    kin: Vec<(UnitDualQuat<f64>, [f64; 6], Vec<f64>)>,
    tau: Vec<Vec<f64>>,
}

impl<K: Kinodynamics> Kinodynamics for Replay<K> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn joint_name(&self, i: usize) -> &str {
        self.inner.joint_name(i)
    }
    fn joint_kind(&self, i: usize) -> udq::runtime::JointKind {
        self.inner.joint_kind(i)
    }
    fn joint_limits(&self, i: usize) -> udq::runtime::JointLimits {
        self.inner.joint_limits(i)
    }
    fn backend(&self) -> udq::runtime::Backend {
        self.inner.backend()
    }
    fn eval(
        &mut self,
        f: FunctionId,
        inputs: &[&[f64]],
        outputs: &mut [&mut [f64]],
    ) -> Result<(), EvalError> {
        self.inner.eval(f, inputs, outputs)
    }
    fn kinematics(
        &mut self,
        _q: &[f64],
        _qd: &[f64],
        jac: &mut [f64],
    ) -> Result<(UnitDualQuat<f64>, [f64; 6]), EvalError> {
        let (x, a, j) = &self.kin[self.cur];
        jac.copy_from_slice(j);
        Ok((*x, *a))
    }
    fn rnea(&mut self, _: &[f64], _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<(), EvalError> {
        tau.copy_from_slice(&self.tau[self.cur]);
        Ok(())
    }
}

fn controller<K: Kinodynamics>(
    kd: K,
    law: TaskLaw,
    setup: &udq::experiment::Setup,
) -> ResolvedAcceleration<K> {
    let mut ctrl =
        ResolvedAcceleration::new(kd, law, Redundancy::new(setup.q_start_on_path.clone()))
            .expect("controller");
    ctrl.set_lookahead(0.0025).expect("lookahead");
    ctrl
}

const LAWS: [TaskLaw; 2] = [
    TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
    TaskLaw::Decoupled { kp: 190.0, kv: 6.0 },
];

/// A whole controller tick as `udq track` runs it, statically dispatched: kinematics,
/// the control law, the damped least-squares solve with the null-space term, RNEA at the
/// commanded qdd, torque clipping. `control_tick/ROBOT/PATH/LAW`; with `replay` in
/// place of PATH, the same tick with its kinematics and RNEA results replayed
/// (`control_tick/ROBOT/PATH-replay/LAW`: the tick minus those two calls).
fn bench_ticks<K: Kinodynamics + Clone>(
    c: &mut Criterion,
    setup: &udq::experiment::Setup,
    pname: &str,
    kd: K,
) {
    let robot = &setup.robot;
    let states = tick_states(setup);
    for law in LAWS {
        let mut ctrl = controller(kd.clone(), law, setup);
        let mut tick = ctrl.new_tick();
        let mut k = 0;
        c.bench_function(
            &format!("control_tick/{robot}/{pname}/{}", law.name()),
            |b| {
                b.iter(|| {
                    k = (k + 1) % states.len();
                    let (q, qd, d) = &states[k];
                    ctrl.tick(black_box(q), qd, d, &mut tick).unwrap();
                    black_box(&tick);
                })
            },
        );
    }
    // the torque-bounded coupled tick: `coupled_bounded` with the effort limits scaled so
    // that a bound is active in (nearly) every state, `coupled_bounded_idle` with
    // limits so high that none is (the same states and settings as `coupled`)
    for (id, scale) in [("coupled_bounded", 0.05), ("coupled_bounded_idle", 1e3)] {
        let mut ctrl = controller(kd.clone(), LAWS[0], setup);
        ctrl.scale_effort_limits(scale).expect("limits");
        ctrl.set_gravity_compensated(scale < 1.0);
        ctrl.set_torque_bound(TorqueBound::BOUNDED).expect("bound");
        let mut tick = ctrl.new_tick();
        let (mut active, mut iterations, mut infeasible) = (0, 0, 0);
        for (q, qd, d) in &states {
            ctrl.tick(q, qd, d, &mut tick).unwrap();
            active += usize::from(tick.bound.at_bound());
            iterations += tick.bound.iterations as usize;
            infeasible += usize::from(tick.bound.infeasible);
        }
        eprintln!(
            "control_tick/{robot}/{pname}/{id}: a bound is active in {active} of {} states \
             ({:.1} active-set iterations per tick, {infeasible} infeasible)",
            states.len(),
            iterations as f64 / states.len() as f64
        );
        let mut k = 0;
        c.bench_function(&format!("control_tick/{robot}/{pname}/{id}"), |b| {
            b.iter(|| {
                k = (k + 1) % states.len();
                let (q, qd, d) = &states[k];
                ctrl.tick(black_box(q), qd, d, &mut tick).unwrap();
                black_box(&tick);
            })
        });
    }
    // the replayed form: record each state's kinematics and the tick's RNEA result
    let mut kin = Vec::new();
    let mut taus = Vec::new();
    let mut probe = controller(kd.clone(), LAWS[0], setup);
    let mut tick = probe.new_tick();
    for (q, qd, d) in &states {
        let mut jac = vec![0.0; 6 * q.len()];
        let (x, a) = probe.kinodynamics().kinematics(q, qd, &mut jac).unwrap();
        kin.push((x, a, jac));
        probe.tick(q, qd, d, &mut tick).unwrap();
        taus.push(tick.tau_unclipped.clone());
    }
    for law in LAWS {
        let replay = Replay {
            inner: kd.clone(),
            cur: 0,
            kin: kin.clone(),
            tau: taus.clone(),
        };
        let mut ctrl = controller(replay, law, setup);
        let mut tick = ctrl.new_tick();
        let mut k = 0;
        c.bench_function(
            &format!("control_tick/{robot}/{pname}-replay/{}", law.name()),
            |b| {
                b.iter(|| {
                    k = (k + 1) % states.len();
                    ctrl.kinodynamics().cur = k;
                    let (q, qd, d) = &states[k];
                    ctrl.tick(black_box(q), qd, d, &mut tick).unwrap();
                    black_box(&tick);
                })
            },
        );
    }
}

fn bench_control_tick(c: &mut Criterion, robot: &str) {
    let (_, model) = udq::generated_robot(robot).expect("generated robot");
    let Ok(cfg) = udq::experiment::default_config_for(robot) else {
        return;
    };
    let Ok(setup) = udq::experiment::setup(robot, model, cfg) else {
        return;
    };
    struct Generated<'a, 'c>(&'c mut Criterion, &'a udq::experiment::Setup);
    impl udq::generated::RobotFn for Generated<'_, '_> {
        type Output = ();
        fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) {
            bench_ticks(self.0, self.1, "generated", robot)
        }
    }
    udq::generated::with_robot(robot, Generated(c, &setup)).expect("generated robot");
    bench_ticks(c, &setup, "generic", GenericChain::new(setup.model.clone()));
}

fn benches(c: &mut Criterion) {
    let started = std::time::SystemTime::now();
    for info in udq::generated::ROBOTS {
        let mut generated = (info.make)();
        let (_, generic_model) = udq::generated_robot(info.name).expect("generated robot");
        let mut generic = GenericChain::new(generic_model);
        bench_robot(c, info.name, "generated", generated.as_mut());
        bench_robot(c, info.name, "generic", &mut generic);
        bench_control_tick(c, info.name);
    }
    warn_where_generated_is_not_faster(started);
}

/// Where criterion writes its results: `CRITERION_HOME`, else `CARGO_TARGET_DIR/criterion`,
/// else `criterion` beside `release/` of this executable's target directory.
fn criterion_dir() -> Option<std::path::PathBuf> {
    if let Some(h) = std::env::var_os("CRITERION_HOME") {
        return Some(h.into());
    }
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(std::path::PathBuf::from(t).join("criterion"));
    }
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.parent()?.join("criterion"))
}

/// The median (ns) of benchmark `id` if this run measured it (written after `since`).
fn median_ns(dir: &std::path::Path, id: &str, since: std::time::SystemTime) -> Option<f64> {
    let file = dir.join(id.replace('/', "_")).join("new/estimates.json");
    if std::fs::metadata(&file).ok()?.modified().ok()? < since {
        return None;
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file).ok()?).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// A warning line for every function (and the coupled tick) where this run's generated
/// median is not below the generic one: the generator must never lose (issue 19).
fn warn_where_generated_is_not_faster(since: std::time::SystemTime) {
    let Some(dir) = criterion_dir() else { return };
    for info in udq::generated::ROBOTS {
        let ids = FUNCTIONS
            .iter()
            .map(|f| {
                (
                    format!("{}/{}/generated", f.name, info.name),
                    format!("{}/{}/generic", f.name, info.name),
                )
            })
            .chain(["coupled", "coupled_bounded"].map(|law| {
                (
                    format!("control_tick/{}/generated/{law}", info.name),
                    format!("control_tick/{}/generic/{law}", info.name),
                )
            }));
        for (gen, generic) in ids {
            if let (Some(a), Some(b)) = (
                median_ns(&dir, &gen, since),
                median_ns(&dir, &generic, since),
            ) {
                if a >= b {
                    println!("warning: {gen} is not faster than the generic path: {a:.0} ns >= {b:.0} ns");
                }
            }
        }
    }
}

criterion_group! {
    name = kinodynamics;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .sample_size(30);
    targets = benches
}
criterion_main!(kinodynamics);
