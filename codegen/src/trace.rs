//! Tracing: the runtime's generic algorithms run on [`Sym`] with the robot's constants.
//! Every loop unrolls, every multiplication by a structural zero folds away, and what is
//! left is the expression graph of one robot-specific function.

use crate::graph::{Graph, InputKind};
use crate::sym::{Sym, Trace};
use udq_runtime::functions::{evaluate_traced, Epilogue, Function, FUNCTIONS};
use udq_runtime::{ChainParams, OpCount, Scalar, Workspace};

/// One output array of a generated function.
#[derive(Clone, Debug)]
pub struct Output {
    pub name: &'static str,
    pub values: Vec<u32>,
}

/// The name of the array an [`Epilogue`] with terms takes from the traced part (in place
/// of the function's outputs 0 and 1): a local of the generated function, uninitialised
/// until the traced part has written every entry (`core::mem::MaybeUninit`).
pub const TERMS: &str = "terms";

/// A traced function: its graph, the input arrays it takes (in order) and its outputs.
pub struct Traced {
    pub name: &'static str,
    /// The table entry's doc comment.
    pub doc: &'static str,
    pub graph: Graph,
    pub inputs: Vec<InputKind>,
    pub outputs: Vec<Output>,
    /// The runtime calls the generated function ends with, if any (the outputs are then
    /// the epilogue's operands, as [`Epilogue`] says: `terms` in place of the function's
    /// outputs 0 and 1 where it has them).
    pub epilogue: Option<Epilogue>,
}

impl Traced {
    /// Every output value, in order.
    pub fn output_values(&self) -> Vec<u32> {
        self.outputs
            .iter()
            .flat_map(|o| o.values.iter().copied())
            .collect()
    }

    /// The operations of the generated function for an `n`-joint chain: the traced
    /// graph's live nodes and its [`Epilogue`]'s dense step. The one count: the
    /// generated doc comments, `OP_COUNTS`, `OP_COUNTS_AS_WRITTEN` and `udq robots` all
    /// come from here.
    pub fn op_count(&self, n: usize) -> OpCount {
        let mut ops = self.graph.count(&self.graph.live(&self.output_values()));
        if let Some(e) = self.epilogue {
            let epilogue = epilogue_op_count(e, n);
            ops.adds += epilogue.adds;
            ops.muls += epilogue.muls;
            ops.negs += epilogue.negs;
        }
        ops
    }
}

/// The operations the [`Epilogue`] `e` runs for an `n`-joint chain: its products'
/// ([`Epilogue::product_op_count`]) and, for one with `terms`, the sweep's, counted by
/// tracing `derivative_sweep` on symbolic terms (nothing folds: every term is unknown).
pub fn epilogue_op_count(e: Epilogue, n: usize) -> OpCount {
    let mut ops = OpCount::default();
    if let Some(len) = e.terms(n) {
        let t = Trace::start();
        let mut terms = t.inputs(crate::graph::InputKind::Q, len);
        let mut dq = vec![Sym::from_f64(0.0); n * n];
        let mut dqd = vec![Sym::from_f64(0.0); n * n];
        udq_runtime::dynamics::sweep::derivative_sweep(n, &mut terms, &mut dq, &mut dqd);
        let g = t.finish();
        let outs: Vec<u32> = dq.iter().chain(&dqd).map(|s| s.0).collect();
        ops = g.count(&g.live(&outs));
    }
    let (adds, muls, negs) = e.product_op_count(n);
    ops.adds += adds;
    ops.muls += muls;
    ops.negs += negs;
    ops
}

/// Traces the table entry `f`: the runtime's [`evaluate_traced`] on [`Sym`], with the
/// chain's constants and symbolic inputs (everything but the function's [`Epilogue`]).
pub fn trace(f: &'static Function, p: &ChainParams<f64>) -> Traced {
    let t = Trace::start();
    let n = p.dof();
    let ps: ChainParams<Sym> = p.cast();
    let mut ws = Workspace::new(&ps);
    let inputs: Vec<Vec<Sym>> = f.inputs.iter().map(|&k| t.inputs(k, n)).collect();
    // the arrays the traced part writes: the outputs, or `terms` in place of outputs 0
    // and 1 (Epilogue::terms)
    let shapes: Vec<(&'static str, usize)> = match f.epilogue.and_then(|e| e.terms(n)) {
        Some(len) => std::iter::once((TERMS, len))
            .chain(f.outputs[2..].iter().map(|o| (o.name, o.shape.len(n))))
            .collect(),
        None => f.outputs.iter().map(|o| (o.name, o.shape.len(n))).collect(),
    };
    let mut outputs: Vec<Vec<Sym>> = shapes
        .iter()
        .map(|&(_, len)| vec![Sym::from_f64(0.0); len])
        .collect();
    {
        let i: Vec<&[Sym]> = inputs.iter().map(|v| v.as_slice()).collect();
        let mut o: Vec<&mut [Sym]> = outputs.iter_mut().map(|v| v.as_mut_slice()).collect();
        evaluate_traced(f.id, &ps, &mut ws, &i, &mut o);
    }
    let graph = t.finish();
    Traced {
        name: f.name,
        doc: f.doc,
        graph,
        inputs: f.inputs.to_vec(),
        outputs: shapes
            .iter()
            .zip(outputs)
            .map(|(&(name, _), values)| Output {
                name,
                values: values.iter().map(|s| s.0).collect(),
            })
            .collect(),
        epilogue: f.epilogue,
    }
}

/// Every function of the table [`FUNCTIONS`], traced.
pub fn trace_all(p: &ChainParams<f64>) -> Vec<Traced> {
    FUNCTIONS.iter().map(|f| trace(f, p)).collect()
}
