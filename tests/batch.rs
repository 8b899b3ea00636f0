//! The batch path (`udq_runtime::batch`): for every function of the table, every manifest
//! robot and both paths, batch results equal single calls state by state (the generic
//! path bit for bit, the generated lane kernels to 1e-12 of the output's scale: they fuse
//! multiply-adds that a default build's scalar code rounds twice), at batch sizes around
//! the lane count; thread counts give identical bytes; a bad state is reported by index
//! and leaves the others right; wrong array lengths are typed errors.

mod common;

use udq::runtime::batch::{eval_batch, BatchError, BatchOptions, StateError};
use udq::runtime::lanes::Isa;
use udq::runtime::registry::RobotFn;
use udq::runtime::{EvalError, Function, GenericChain, Input, Kinodynamics, FUNCTIONS};

/// Row-major inputs of `count` random states (q within the limits).
struct States {
    count: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

impl States {
    fn new(model: &udq::runtime::ChainModel, count: usize, seed: u64) -> Self {
        let mut rng = common::Rng::new(seed);
        let mut s = States {
            count,
            q: vec![],
            qd: vec![],
            qdd: vec![],
            tau: vec![],
        };
        for _ in 0..count {
            let (q, qd, qdd) = rng.state(model);
            s.q.extend(q);
            s.qd.extend(qd);
            s.qdd.extend(qdd);
            s.tau
                .extend((0..model.dof()).map(|_| rng.uniform(-5.0, 5.0)));
        }
        s
    }
    fn get(&self, k: Input) -> &[f64] {
        match k {
            Input::Q => &self.q,
            Input::Qd => &self.qd,
            Input::Qdd => &self.qdd,
            Input::Tau => &self.tau,
        }
    }
    fn inputs(&self, f: &Function) -> Vec<&[f64]> {
        f.inputs.iter().map(|&k| self.get(k)).collect()
    }
}

fn batch<K: Kinodynamics + Clone + Send>(
    kd: &mut K,
    f: &Function,
    s: &States,
    threads: usize,
) -> (Vec<Vec<f64>>, Result<(), BatchError>) {
    let n = kd.dof();
    let mut out: Vec<Vec<f64>> = f
        .outputs
        .iter()
        .map(|o| vec![0.0; s.count * o.shape.len(n)])
        .collect();
    let r = {
        let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
        eval_batch(
            kd,
            f.id,
            &s.inputs(f),
            &mut refs,
            &BatchOptions::threads(threads),
        )
    };
    (out, r)
}

/// Single calls, state by state; `None` for a state the call refused. Through the trait
/// object (compiled in udq-generated): calling `eval` on a generated robot's own type
/// would compile every generated body into this test crate with full debug info, which
/// overflows rustc's stack (the workspace builds udq-generated without debug info).
fn singles(kd: &mut dyn Kinodynamics, f: &Function, s: &States) -> Vec<Option<Vec<Vec<f64>>>> {
    let n = kd.dof();
    (0..s.count)
        .map(|k| {
            let ins: Vec<&[f64]> = s
                .inputs(f)
                .into_iter()
                .map(|x| &x[k * n..(k + 1) * n])
                .collect();
            let mut out = f.output_buffers(n);
            let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
            kd.eval(f.id, &ins, &mut refs).ok().map(|_| out)
        })
        .collect()
}

/// Batch equals single calls, state by state: exactly, or within `rel` of the largest
/// entry of that state's output (at least 1).
fn assert_matches_singles<K: Kinodynamics + Clone + Send>(
    what: &str,
    kd: &mut K,
    single_kd: &mut dyn Kinodynamics,
    s: &States,
    rel: f64,
) {
    let n = kd.dof();
    for f in &FUNCTIONS {
        let (out, r) = batch(kd, f, s, 1);
        let single = singles(single_kd, f, s);
        match &r {
            Ok(()) => assert!(single.iter().all(Option::is_some), "{what} {}", f.name),
            Err(e) => panic!("{what} {} ({} states): {e}", f.name, s.count),
        }
        for (k, one) in single.iter().enumerate() {
            let one = one.as_ref().unwrap();
            for (o, (b, a)) in f.outputs.iter().zip(out.iter().zip(one)) {
                let len = o.shape.len(n);
                let row = &b[k * len..(k + 1) * len];
                let scale = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (j, (x, y)) in row.iter().zip(a).enumerate() {
                    assert!(
                        (x - y).abs() <= rel * scale,
                        "{what} {} {}[{j}] state {k} of {}: batch {x} single {y}",
                        f.name,
                        o.name,
                        s.count
                    );
                }
            }
        }
    }
}

/// The batch sizes around the lane count of this machine's kernels.
fn sizes() -> Vec<usize> {
    let l = Isa::current().lanes();
    let mut v = vec![1, l.saturating_sub(1).max(1), l + 1, 1023, 1024];
    v.dedup();
    v
}

struct Check {
    name: String,
    model: udq::runtime::ChainModel,
}

impl RobotFn for Check {
    type Output = ();
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, mut robot: K) {
        let mut generic = GenericChain::new(self.model.clone());
        let mut single_generic = generic.clone();
        let mut single_generated = udq::generated::robot(&self.name).unwrap();
        for (i, count) in sizes().into_iter().enumerate() {
            let s = States::new(&self.model, count, 100 + i as u64);
            // the generic path runs each state through the same eval: the same bits
            let name = &self.name;
            assert_matches_singles(
                &format!("{name} generic"),
                &mut generic,
                &mut single_generic,
                &s,
                0.0,
            );
            assert_matches_singles(
                &format!("{name} generated"),
                &mut robot,
                single_generated.as_mut(),
                &s,
                1e-12,
            );
        }
    }
}

#[test]
fn batch_equals_single_calls_on_every_robot_function_and_path() {
    for (name, model) in common::manifest_models() {
        udq::generated::with_robot(
            &name,
            Check {
                name: name.clone(),
                model,
            },
        )
        .unwrap();
    }
}

struct Threads {
    model: udq::runtime::ChainModel,
}

impl RobotFn for Threads {
    type Output = ();
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, mut robot: K) {
        let mut generic = GenericChain::new(self.model.clone());
        let s = States::new(&self.model, 1023, 7);
        for f in &FUNCTIONS {
            let bits = |v: Vec<Vec<f64>>| -> Vec<Vec<u64>> {
                v.into_iter()
                    .map(|o| o.into_iter().map(f64::to_bits).collect())
                    .collect()
            };
            let one = bits(batch(&mut robot, f, &s, 1).0);
            let generic_one = bits(batch(&mut generic, f, &s, 1).0);
            for t in [2, 4, 0] {
                assert_eq!(bits(batch(&mut robot, f, &s, t).0), one, "{} t{t}", f.name);
                assert_eq!(
                    bits(batch(&mut generic, f, &s, t).0),
                    generic_one,
                    "{} generic t{t}",
                    f.name
                );
            }
        }
    }
}

#[test]
fn every_thread_count_gives_the_same_bytes() {
    let model = common::model("baxter_right");
    udq::generated::with_robot("baxter_right", Threads { model }).unwrap();
}

struct BadState {
    model: udq::runtime::ChainModel,
}

impl RobotFn for BadState {
    type Output = ();
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, mut robot: K) {
        let n = self.model.dof();
        let mut generic = GenericChain::new(self.model.clone());
        let good = States::new(&self.model, 20, 3);
        let mut bad = States::new(&self.model, 20, 3);
        bad.q[7 * n + 2] = f64::NAN;
        bad.qd[11 * n] = f64::INFINITY;
        for f in &FUNCTIONS {
            for threads in [1, 2] {
                for (path, expect) in [
                    ("generated", batch(&mut robot, f, &good, 1).0),
                    ("generic", batch(&mut generic, f, &good, 1).0),
                ] {
                    let (out, r) = if path == "generated" {
                        batch(&mut robot, f, &bad, threads)
                    } else {
                        batch(&mut generic, f, &bad, threads)
                    };
                    let reads_qd = f.inputs.contains(&Input::Qd);
                    let mut want = vec![StateError {
                        state: 7,
                        error: EvalError::NonFinite {
                            arg: "q",
                            index: 2,
                            value: f64::NAN,
                        },
                    }];
                    if reads_qd {
                        want.push(StateError {
                            state: 11,
                            error: EvalError::NonFinite {
                                arg: "qd",
                                index: 0,
                                value: f64::INFINITY,
                            },
                        });
                    }
                    let Err(BatchError::States { failed, states }) = r else {
                        panic!("{path} {}: {r:?}", f.name)
                    };
                    assert_eq!(states, 20);
                    // NaN != NaN: compare the report without the value, then the value
                    assert_eq!(failed.len(), want.len(), "{path} {}: {failed:?}", f.name);
                    for (got, w) in failed.iter().zip(&want) {
                        assert_eq!(got.state, w.state);
                        match (&got.error, &w.error) {
                            (
                                EvalError::NonFinite { arg, index, value },
                                EvalError::NonFinite {
                                    arg: a2, index: i2, ..
                                },
                            ) => {
                                assert_eq!((arg, index), (a2, i2));
                                assert!(!value.is_finite());
                            }
                            other => panic!("{other:?}"),
                        }
                    }
                    let failed_states: Vec<usize> = failed.iter().map(|s| s.state).collect();
                    for (o, (got, exp)) in f.outputs.iter().zip(out.iter().zip(&expect)) {
                        let len = o.shape.len(n);
                        for k in 0..20 {
                            let (g, e) =
                                (&got[k * len..(k + 1) * len], &exp[k * len..(k + 1) * len]);
                            if failed_states.contains(&k) {
                                assert!(
                                    g.iter().all(|v| v.is_nan()),
                                    "{path} {} state {k}",
                                    f.name
                                );
                            } else {
                                assert_eq!(g, e, "{path} {} state {k}", f.name);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn a_bad_state_is_reported_by_index_and_the_others_are_right() {
    let model = common::model("panda");
    udq::generated::with_robot("panda", BadState { model }).unwrap();
}

#[test]
fn wrong_array_lengths_are_typed_errors_naming_the_input() {
    let model = common::model("ur5");
    let n = model.dof();
    let mut arm = GenericChain::new(model.clone());
    let mut robot = udq::generated::robot("ur5").unwrap();
    let s = States::new(&model, 10, 1);
    let f = udq::runtime::FunctionId::Rnea.spec();
    let mut tau = vec![0.0; 10 * n];
    let short = &s.qd[..9 * n];
    let ragged = &s.q[..10 * n - 1];
    let cases: [(Vec<&[f64]>, EvalError); 3] = [
        (
            vec![&s.q, short, &s.qdd],
            EvalError::Rows {
                arg: "qd",
                row: n,
                got: 9 * n,
                states: Some(10),
            },
        ),
        (
            vec![ragged, &s.qd, &s.qdd],
            EvalError::Rows {
                arg: "q",
                row: n,
                got: 10 * n - 1,
                states: None,
            },
        ),
        (
            vec![&s.q, &s.qd],
            EvalError::Arity {
                function: "rnea",
                inputs: (3, 2),
                outputs: (1, 1),
            },
        ),
    ];
    for (ins, want) in cases {
        for threads in [1, 2] {
            let r = eval_batch(
                &mut arm,
                f.id,
                &ins,
                &mut [&mut tau],
                &BatchOptions::threads(threads),
            );
            assert_eq!(r, Err(BatchError::Call(want.clone())));
            // through the trait object too (eval_rows)
            let r = robot.eval_rows(f.id, &ins, &mut [&mut tau], &mut |_, _| panic!("no state"));
            assert_eq!(r, Err(want.clone()));
        }
    }
    // an output of the wrong length
    let mut tau_short = vec![0.0; 10 * n - n];
    let r = eval_batch(
        &mut arm,
        f.id,
        &s.inputs(f),
        &mut [&mut tau_short],
        &BatchOptions::default(),
    );
    assert_eq!(
        r,
        Err(BatchError::Call(EvalError::Rows {
            arg: "tau",
            row: n,
            got: 9 * n,
            states: Some(10),
        }))
    );
    let msg = BatchError::Call(EvalError::Rows {
        arg: "qd",
        row: 6,
        got: 54,
        states: Some(10),
    })
    .to_string();
    assert_eq!(
        msg,
        "qd has length 54, expected 10 rows of 6 (60), one per state"
    );
    // an empty batch is no error and writes nothing
    let r = eval_batch(
        &mut arm,
        f.id,
        &[&[], &[], &[]],
        &mut [&mut []],
        &BatchOptions::all_cores(),
    );
    assert_eq!(r, Ok(()));
}

#[test]
fn a_massless_arm_refuses_forward_dynamics_for_the_whole_batch() {
    let model = udq::runtime::model::chain_from_urdf_file(
        common::repo().join("codegen/tests/data/massless_arm.urdf"),
        "base",
        "tool",
    )
    .unwrap();
    let n = model.dof();
    let mut arm = GenericChain::new(model.clone());
    let s = States::new(&model, 5, 2);
    let mut qdd = vec![0.0; 5 * n];
    let f = udq::runtime::FunctionId::Aba.spec();
    let r = eval_batch(
        &mut arm,
        f.id,
        &s.inputs(f),
        &mut [&mut qdd],
        &BatchOptions::threads(2),
    );
    assert!(
        matches!(
            r,
            Err(BatchError::Call(EvalError::Massless {
                function: "aba",
                ..
            }))
        ),
        "{r:?}"
    );
    assert!(qdd.iter().all(|&v| v == 0.0), "nothing written");
    // kinematics of the same arm batch fine
    let mut pose = vec![0.0; 5 * 8];
    let fk = udq::runtime::FunctionId::Fk.spec();
    eval_batch(
        &mut arm,
        fk.id,
        &s.inputs(fk),
        &mut [&mut pose],
        &BatchOptions::default(),
    )
    .unwrap();
    assert!(pose.iter().all(|v| v.is_finite()));
}
