//! Every generated function of the largest manifest arm, built with cargo's default dev
//! settings, against the generic path: one state through `eval`, nine (lanes and a
//! tail) through `eval_batch`. Exits with an error naming the first disagreement.

use udq_runtime::batch::{eval_batch, BatchOptions};
use udq_runtime::{ChainModel, GenericChain, Kinodynamics, FUNCTIONS};

#[allow(dead_code)]
mod baxter_right {
    include!(concat!(env!("OUT_DIR"), "/baxter_right.rs"));
}

const STATES: usize = 9;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut gen = baxter_right::Robot;
    let mut generic = GenericChain::new(ChainModel::from_const(&baxter_right::MODEL));
    let n = baxter_right::DOF;
    for f in FUNCTIONS.iter() {
        let inputs: Vec<Vec<f64>> = (0..f.inputs.len())
            .map(|k| {
                (0..STATES * n)
                    .map(|i| 0.3 * ((1 + i + 7 * k) as f64 * 0.61).sin())
                    .collect()
            })
            .collect();
        let ins: Vec<&[f64]> = inputs.iter().map(|v| v.as_slice()).collect();
        let lens: Vec<usize> = f.outputs.iter().map(|o| o.shape.len(n)).collect();
        let mut batch: Vec<Vec<f64>> = lens.iter().map(|&l| vec![0.0; STATES * l]).collect();
        {
            let mut outs: Vec<&mut [f64]> = batch.iter_mut().map(|v| v.as_mut_slice()).collect();
            eval_batch(&mut gen, f.id, &ins, &mut outs, &BatchOptions::default())?;
        }
        for s in 0..STATES {
            let one: Vec<&[f64]> = ins.iter().map(|v| &v[s * n..(s + 1) * n]).collect();
            let mut a: Vec<Vec<f64>> = lens.iter().map(|&l| vec![0.0; l]).collect();
            let mut b = a.clone();
            {
                let mut oa: Vec<&mut [f64]> = a.iter_mut().map(|v| v.as_mut_slice()).collect();
                gen.eval(f.id, &one, &mut oa)?;
                let mut ob: Vec<&mut [f64]> = b.iter_mut().map(|v| v.as_mut_slice()).collect();
                generic.eval(f.id, &one, &mut ob)?;
            }
            for (k, &l) in lens.iter().enumerate() {
                let lanes = &batch[k][s * l..(s + 1) * l];
                for i in 0..l {
                    let scale = b[k][i].abs().max(1.0);
                    let (x, y, z) = (a[k][i], lanes[i], b[k][i]);
                    if (x - z).abs() > 1e-9 * scale || (y - z).abs() > 1e-9 * scale {
                        return Err(format!(
                            "{} output {} [{i}] of state {s}: generated {x:e}, lanes {y:e}, generic {z:e}",
                            f.name, f.outputs[k].name
                        )
                        .into());
                    }
                }
            }
        }
    }
    println!(
        "dev profile (debug info, opt-level 0): all {} functions of baxter_right agree with the generic path on {STATES} states",
        FUNCTIONS.len()
    );
    Ok(())
}
