//! `scaling/FUNCTION/chainN/PATH` for rnea, mass_matrix and aba on the synthetic chains,
//! generated and generic, on 100 fixed-seed random states.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use udq_runtime::sim::{random_configuration, Rng};
use udq_runtime::{ChainModel, GenericChain, Kinodynamics};

fn bench_one(c: &mut Criterion, name: &str, path: &str, kd: &mut dyn Kinodynamics) {
    let n = kd.dof();
    let mut rng = Rng::new(0x5EED);
    let states: Vec<[Vec<f64>; 3]> = (0..100)
        .map(|_| {
            let q = random_configuration(kd, &mut rng);
            let qd = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let x = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            [q, qd, x]
        })
        .collect();
    let mut out = vec![0.0; n];
    let mut m = vec![0.0; n * n];
    let mut k = 0;
    c.bench_function(&format!("scaling/rnea/{name}/{path}"), |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            let [q, qd, x] = &states[k];
            kd.rnea(black_box(q), qd, x, &mut out).unwrap();
            black_box(&out);
        })
    });
    c.bench_function(&format!("scaling/mass_matrix/{name}/{path}"), |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            kd.mass_matrix(black_box(&states[k][0]), &mut m).unwrap();
            black_box(&m);
        })
    });
    c.bench_function(&format!("scaling/aba/{name}/{path}"), |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            let [q, qd, x] = &states[k];
            kd.aba(black_box(q), qd, x, &mut out).unwrap();
            black_box(&out);
        })
    });
}

fn benches(c: &mut Criterion) {
    for (name, mut generated, model) in udq_scaling::chains() {
        bench_one(c, name, "generated", generated.as_mut());
        let mut generic = GenericChain::new(ChainModel::from_const(model));
        bench_one(c, name, "generic", &mut generic);
    }
}

criterion_group! {
    name = scaling;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .sample_size(30);
    targets = benches
}
criterion_main!(scaling);
