//! What every target does with a model it managed to read: every function of the table
//! on both implementations' inputs at a few states. Errors are fine; a panic is a bug.

use udq::runtime::{ChainModel, GenericChain, Kinodynamics, FUNCTIONS};

pub fn exercise(model: ChainModel) {
    let n = model.dof();
    if n > 64 {
        return; // long chains are the scale tests' business, not the fuzzer's
    }
    let mut kd = GenericChain::new(model);
    for x in [0.0, 0.5, -2.0] {
        let v: Vec<f64> = (0..n).map(|i| x * (1.0 + i as f64)).collect();
        for f in &FUNCTIONS {
            let inputs: Vec<&[f64]> = f.inputs.iter().map(|_| &v[..]).collect();
            let mut bufs: Vec<Vec<f64>> = f.output_buffers(n);
            let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|b| &mut b[..]).collect();
            let _ = kd.eval(f.id, &inputs, &mut outs);
        }
    }
}
