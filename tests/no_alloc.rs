//! Hot paths allocate nothing: a counting global allocator over 1000 controller ticks of
//! each law on both paths (after the first tick), and over every generated and generic
//! kinematics / dynamics call.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use udq::experiment;
use udq::runtime::control::{
    Keep, LimitBounds, Redundancy, ResolvedAcceleration, TaskLaw, TorqueBound,
};
use udq::runtime::{FunctionId, GenericChain, Kinodynamics, FUNCTIONS};

struct Counting;

thread_local! {
    // const-initialised and without a destructor: using it never allocates
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

#[test]
fn the_counter_counts() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))) >= 1);
}

fn setup() -> experiment::Setup {
    let (_, model) = udq::generated_robot("baxter_right").unwrap();
    let cfg = experiment::default_config_for("baxter_right").unwrap();
    experiment::setup("baxter_right", model, cfg).unwrap()
}

fn ticks_allocate<K: Kinodynamics>(kd: K, law: TaskLaw, s: &experiment::Setup) -> u64 {
    ticks_allocate_bounded(kd, law, TorqueBound::Clip, s).0
}

/// Allocations over the ticks, and how many ticks a bound shaped.
fn ticks_allocate_bounded<K: Kinodynamics>(
    kd: K,
    law: TaskLaw,
    bound: TorqueBound,
    s: &experiment::Setup,
) -> (u64, usize) {
    let mut ctrl =
        ResolvedAcceleration::new(kd, law, Redundancy::new(s.q_start_on_path.clone())).unwrap();
    ctrl.set_lookahead(0.0025).unwrap();
    if bound != TorqueBound::Clip {
        // limits low enough that the bounded law acts in most ticks
        ctrl.scale_effort_limits(0.02).unwrap();
        ctrl.set_gravity_compensated(true);
    }
    ctrl.set_torque_bound(bound).unwrap();
    let mut tick = ctrl.new_tick();
    // states and desired samples made beforehand: only the ticks are counted
    let states: Vec<(Vec<f64>, Vec<f64>, _)> = (0..1000)
        .map(|k| {
            let q: Vec<f64> = s
                .q_start_on_path
                .iter()
                .enumerate()
                .map(|(i, v)| v + 0.3 * ((k + i) as f64 * 0.01).sin())
                .collect();
            let qd = (0..q.len())
                .map(|i| 0.2 * ((k + 3 * i) as f64).cos())
                .collect();
            (q, qd, s.trajectory.sample(0.02 * k as f64))
        })
        .collect();
    ctrl.tick(&states[0].0, &states[0].1, &states[0].2, &mut tick)
        .unwrap();
    let mut at_bound = 0;
    let n = allocations(|| {
        for (q, qd, d) in &states {
            ctrl.tick(q, qd, d, &mut tick).unwrap();
            at_bound += usize::from(tick.bound.at_bound());
        }
    });
    (n, at_bound)
}

#[test]
fn a_thousand_bounded_ticks_on_both_paths_allocate_nothing() {
    let s = setup();
    for keep in [Keep::Nearest, Keep::Direction, Keep::Feedforward] {
        let limits = Some(LimitBounds {
            period: 0.005,
            max_deceleration: 20.0,
        });
        let bound = TorqueBound::Bounded { keep, limits };
        let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
        let generic = ticks_allocate_bounded(GenericChain::new(s.model.clone()), law, bound, &s);
        let generated = ticks_allocate_bounded(
            udq::generated::robot("baxter_right").unwrap(),
            law,
            bound,
            &s,
        );
        assert_eq!((generic.0, generated.0), (0, 0), "{keep:?}");
        assert!(
            generic.1 > 500 && generated.1 > 500,
            "{keep:?}: {generic:?} {generated:?}"
        );
    }
}

#[test]
fn a_thousand_ticks_of_each_law_on_both_paths_allocate_nothing() {
    let s = setup();
    for law in [
        TaskLaw::Coupled { kp: 190.0, kv: 6.0 },
        TaskLaw::Decoupled { kp: 190.0, kv: 6.0 },
    ] {
        let generic = ticks_allocate(GenericChain::new(s.model.clone()), law, &s);
        let generated = ticks_allocate(udq::generated::robot("baxter_right").unwrap(), law, &s);
        assert_eq!((generic, generated), (0, 0), "{}", law.name());
    }
}

fn calls_allocate(kd: &mut dyn Kinodynamics) -> u64 {
    let n = kd.dof();
    let (q, qd, x) = (vec![0.3; n], vec![-0.2; n], vec![0.1; n]);
    let (mut jac, mut m, mut out) = (vec![0.0; 6 * n], vec![0.0; n * n], vec![0.0; n]);
    // the first call may size a workspace lazily
    kd.rnea(&q, &qd, &x, &mut out).unwrap();
    allocations(|| {
        for _ in 0..100 {
            kd.fk(&q).unwrap();
            kd.jacobian(&q, &mut jac).unwrap();
            kd.jacobian_dot(&q, &qd, &mut jac).unwrap();
            kd.jdot_qd(&q, &qd).unwrap();
            kd.kinematics(&q, &qd, &mut jac).unwrap();
            kd.rnea(&q, &qd, &x, &mut out).unwrap();
            kd.mass_matrix(&q, &mut m).unwrap();
            kd.nonlinear(&q, &qd, &mut out).unwrap();
            kd.gravity(&q, &mut out).unwrap();
            kd.aba(&q, &qd, &x, &mut out).unwrap();
        }
    }) + table_calls_allocate(kd)
}

/// Every function of the table through `eval`, arguments made beforehand.
fn table_calls_allocate(kd: &mut dyn Kinodynamics) -> u64 {
    let n = kd.dof();
    let state = [vec![0.3; n], vec![-0.2; n], vec![0.1; n], vec![0.5; n]];
    let mut bufs: Vec<Vec<Vec<f64>>> = FUNCTIONS.iter().map(|f| f.output_buffers(n)).collect();
    type Call<'a> = (FunctionId, Vec<&'a [f64]>, Vec<&'a mut [f64]>);
    let mut calls: Vec<Call> = FUNCTIONS
        .iter()
        .zip(&mut bufs)
        .map(|(f, b)| {
            let inputs = f.inputs.iter().map(|&k| &state[k as usize][..]).collect();
            (f.id, inputs, b.iter_mut().map(|v| &mut v[..]).collect())
        })
        .collect();
    allocations(|| {
        for _ in 0..100 {
            for (id, inputs, outputs) in calls.iter_mut() {
                kd.eval(*id, inputs, outputs).unwrap();
            }
        }
    })
}

#[test]
fn every_generated_and_generic_function_allocates_nothing() {
    for info in udq::generated::ROBOTS {
        let mut generated = (info.make)();
        let (_, model) = udq::generated_robot(info.name).unwrap();
        let mut generic = GenericChain::new(model);
        assert_eq!(
            calls_allocate(generated.as_mut()),
            0,
            "{} generated",
            info.name
        );
        assert_eq!(calls_allocate(&mut generic), 0, "{} generic", info.name);
    }
}

/// One single-threaded batch of 37 states (9 groups of 4 lanes and a tail) of every
/// function, after one warm-up batch (which caches the instruction set).
fn batch_calls_allocate<K: Kinodynamics + Clone + Send>(kd: &mut K) -> u64 {
    use udq::runtime::batch::{eval_batch, BatchOptions};
    let n = kd.dof();
    let count = 37;
    let q: Vec<f64> = (0..count * n).map(|i| 0.01 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..count * n).map(|i| 0.3 - 0.005 * i as f64).collect();
    let mut total = 0;
    for f in &FUNCTIONS {
        let inputs: Vec<&[f64]> = f
            .inputs
            .iter()
            .map(|_| &q[..])
            .chain([&qd[..]])
            .take(f.inputs.len())
            .collect();
        let mut out: Vec<Vec<f64>> = f
            .outputs
            .iter()
            .map(|o| vec![0.0; count * o.shape.len(n)])
            .collect();
        let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
        let opts = BatchOptions::default();
        eval_batch(kd, f.id, &inputs, &mut refs, &opts).unwrap();
        total += allocations(|| {
            eval_batch(kd, f.id, &inputs, &mut refs, &opts).unwrap();
        });
    }
    total
}

#[test]
fn single_threaded_batches_allocate_nothing() {
    let (_, model) = udq::generated_robot("baxter_right").unwrap();
    let mut generated = udq::generated::baxter_right::Robot;
    let mut generic = GenericChain::new(model);
    assert_eq!(batch_calls_allocate(&mut generated), 0);
    assert_eq!(batch_calls_allocate(&mut generic), 0);
}

#[test]
fn a_refused_tick_allocates_nothing() {
    // the error names the input and carries the value; no message string is made
    let s = setup();
    let law = TaskLaw::Coupled { kp: 190.0, kv: 6.0 };
    let mut ctrl = ResolvedAcceleration::new(
        udq::generated::robot("baxter_right").unwrap(),
        law,
        Redundancy::new(s.q_start_on_path.clone()),
    )
    .unwrap();
    let mut tick = ctrl.new_tick();
    let des = s.trajectory.sample(0.5);
    let mut bad_q = s.q_start_on_path.clone();
    bad_q[4] = f64::NAN;
    let qd = vec![0.0; bad_q.len()];
    let short = vec![0.0; 3];
    let mut errors = Vec::with_capacity(2);
    let n = allocations(|| {
        errors.push(ctrl.tick(&bad_q, &qd, &des, &mut tick).unwrap_err());
        errors.push(ctrl.tick(&short, &qd, &des, &mut tick).unwrap_err());
    });
    assert_eq!(n, 0, "{errors:?}");
    assert_eq!(errors[0].to_string(), "q[4] is not finite (NaN)");
    assert_eq!(
        errors[1].to_string(),
        "state has 3 positions and 7 velocities for 7 joints"
    );
}
