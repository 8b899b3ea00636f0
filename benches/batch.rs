//! Criterion benchmarks of the batch path (`udq_runtime::batch::eval_batch`): ids
//! `batch/FUNCTION/ROBOT/PATH/tTHREADS` over N = 1024 states, reported per state
//! (`Throughput::Elements(1024)`: criterion's "thrpt" is states per second, and the time
//! divided by 1024 is ns per state, the unit of the single-call benchmarks and of the
//! peers' `pinocchio_batch`). Generated code runs on the lane kernels the CPU has
//! (`udq robots` says which); `UDQ_ISA=avx2|scalar` picks a narrower one.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use udq::runtime::batch::{eval_batch, BatchOptions};
use udq::runtime::sim::{random_configuration, Rng};
use udq::runtime::{FunctionId, GenericChain, Input, Kinodynamics};

const STATES: usize = 1024;

const FUNCTIONS: [FunctionId; 7] = [
    FunctionId::Fk,
    FunctionId::Kinematics,
    FunctionId::Rnea,
    FunctionId::MassMatrix,
    FunctionId::Aba,
    FunctionId::RneaDerivatives,
    FunctionId::AbaDerivatives,
];

/// Row-major `(N, n)` inputs of N fixed-seed random states within the joint limits.
fn inputs(kd: &dyn Kinodynamics) -> [Vec<f64>; 4] {
    let n = kd.dof();
    let mut rng = Rng::new(0x5EED);
    let mut v: [Vec<f64>; 4] = Default::default();
    for _ in 0..STATES {
        v[0].extend(random_configuration(kd, &mut rng));
        v[1].extend((0..n).map(|_| rng.range(-1.0, 1.0)));
        v[2].extend((0..n).map(|_| rng.range(-1.0, 1.0)));
        v[3].extend((0..n).map(|_| rng.range(-5.0, 5.0)));
    }
    v
}

fn bench_path<K: Kinodynamics + Clone + Send>(
    c: &mut Criterion,
    robot: &str,
    path: &str,
    mut kd: K,
) {
    let n = kd.dof();
    let data = inputs(&kd);
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(STATES as u64));
    for id in FUNCTIONS {
        let f = id.spec();
        let ins: Vec<&[f64]> = f
            .inputs
            .iter()
            .map(|k| match k {
                Input::Q => &data[0][..],
                Input::Qd => &data[1][..],
                Input::Qdd => &data[2][..],
                Input::Tau => &data[3][..],
            })
            .collect();
        let mut out: Vec<Vec<f64>> = f
            .outputs
            .iter()
            .map(|o| vec![0.0; STATES * o.shape.len(n)])
            .collect();
        for threads in [1, 2] {
            let opts = BatchOptions::threads(threads);
            let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
            group.bench_function(format!("{}/{robot}/{path}/t{threads}", f.name), |b| {
                b.iter(|| {
                    eval_batch(&mut kd, id, black_box(&ins), &mut refs, &opts).unwrap();
                    black_box(&refs);
                })
            });
        }
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    for info in udq::generated::ROBOTS {
        struct Generated<'c>(&'c mut Criterion, &'static str);
        impl udq::generated::RobotFn for Generated<'_> {
            type Output = ();
            fn call<K: Kinodynamics + Clone + Send + 'static>(self, robot: K) {
                bench_path(self.0, self.1, "generated", robot)
            }
        }
        udq::generated::with_robot(info.name, Generated(c, info.name)).expect("generated robot");
        let (_, model) = udq::generated_robot(info.name).expect("generated robot");
        bench_path(c, info.name, "generic", GenericChain::new(model));
    }
}

criterion_group! {
    name = batch;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .sample_size(20);
    targets = benches
}
criterion_main!(batch);
