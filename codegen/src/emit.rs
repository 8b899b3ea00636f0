//! Emission: a traced function becomes a Rust token stream (quote / proc-macro2), checked
//! by parsing it with syn and pretty-printed with prettyplease.

use crate::graph::{Graph, InputKind, Node, OpCount};
use crate::trace::Traced;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;
use udq_runtime::functions::Epilogue;

/// A Rust expression for the constant `x` in the scalar `S`.
pub fn constant_tokens(x: f64) -> TokenStream {
    if x.is_nan() {
        return quote!(S::from_f64(f64::NAN));
    }
    if x.is_infinite() {
        return if x > 0.0 {
            quote!(S::from_f64(f64::INFINITY))
        } else {
            quote!(S::from_f64(f64::NEG_INFINITY))
        };
    }
    let lit = f64_literal(x.abs());
    if x < 0.0 {
        quote!(S::from_f64(-#lit))
    } else {
        quote!(S::from_f64(#lit))
    }
}

/// The shortest round-trip literal of a non-negative finite `x` (`0.5`, `1e-20`, `2.0`).
pub fn f64_literal(x: f64) -> syn::LitFloat {
    let mut s = format!("{x:?}");
    if !s.contains(['.', 'e']) {
        s.push_str(".0");
    }
    syn::LitFloat::new(&s, Span::call_site())
}

/// A finite or infinite `f64` value as a plain (not generic) expression.
pub fn f64_value_tokens(x: f64) -> TokenStream {
    if x.is_nan() {
        quote!(f64::NAN)
    } else if x == f64::INFINITY {
        quote!(f64::INFINITY)
    } else if x == f64::NEG_INFINITY {
        quote!(f64::NEG_INFINITY)
    } else if x < 0.0 {
        let l = f64_literal(-x);
        quote!(-#l)
    } else {
        let l = f64_literal(x);
        quote!(#l)
    }
}

fn input_ident(k: InputKind, i: u16) -> Ident {
    format_ident!("{}{}", k.name(), i)
}

/// How a fused node combines its product `x y` with its third operand `c`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MulAdd {
    /// `x y + c`
    Plus,
    /// `c - x y`
    MinusProduct,
    /// `x y - c`
    MinusSum,
}

/// The fused nodes: node -> `(x, y, c, form)`.
type Fused = HashMap<u32, (u32, u32, u32, MulAdd)>;

/// Fused multiply-adds: every live sum or difference with a product operand is written
/// as one `S::mul_add(x, y, c)` (one instruction on targets with FMA, the plain
/// expression elsewhere, see `Scalar::mul_add`), preferring a product nothing else
/// uses. Returns the fused nodes and the liveness of the rewritten graph, where a
/// product stays only if some other node or an output still reads it. The operation
/// counts are those of the graph before fusion.
fn fuse_multiply_adds(g: &Graph, live: &[bool], outputs: &[u32]) -> (Fused, Vec<bool>) {
    let mut uses = vec![0usize; g.nodes.len()];
    for &o in outputs {
        uses[o as usize] += 1;
    }
    for (i, n) in g.nodes.iter().enumerate() {
        if live[i] {
            let (ops, k) = n.operands();
            for &o in &ops[..k] {
                uses[o as usize] += 1;
            }
        }
    }
    let product = |id: u32| match g.nodes[id as usize] {
        Node::Mul(x, y) => Some((x, y)),
        _ => None,
    };
    let mut fused = HashMap::new();
    for (i, n) in g.nodes.iter().enumerate() {
        if !live[i] {
            continue;
        }
        let (a, b, sub) = match *n {
            Node::Add(a, b) => (a, b, false),
            Node::Sub(a, b) => (a, b, true),
            _ => continue,
        };
        // The product to fuse: b's if it is one nothing else needs (or a is none).
        let pick_b = product(b).is_some() && (product(a).is_none() || uses[b as usize] == 1);
        let f = if pick_b {
            let (x, y) = product(b).unwrap();
            (
                x,
                y,
                a,
                if sub {
                    MulAdd::MinusProduct
                } else {
                    MulAdd::Plus
                },
            )
        } else if let Some((x, y)) = product(a) {
            (x, y, b, if sub { MulAdd::MinusSum } else { MulAdd::Plus })
        } else {
            continue;
        };
        fused.insert(i as u32, f);
    }
    let live = g.live_by(outputs, |i| operands(g, &fused, i));
    (fused, live)
}

/// The operands of node `i` once the fused nodes read `x, y, c` instead of their product.
fn operands(g: &Graph, fused: &Fused, i: u32) -> ([u32; 3], usize) {
    match fused.get(&i) {
        Some(&(x, y, c, _)) => ([x, y, c], 3),
        None => {
            let (ops, k) = g.nodes[i as usize].operands();
            ([ops[0], ops[1], 0], k)
        }
    }
}

/// The order the statements are written in: depth first from each output in turn, each
/// node right after its operands. Compilers keep straight-line code close to source
/// order, and this order keeps values live for a short time (fewer spills) where the
/// trace order would compute a whole pass before its results are used. With `by_need`
/// the walk visits a node's operands in decreasing order of the registers their subtrees
/// need (Sethi-Ullman numbers), else in operand order: [`function_tokens`] asks for it
/// where the outputs are at most one value per joint (`rnea`, `aba`, `nonlinear`,
/// `gravity`: a few deep trees, where it measured fewer spills, and on panda and the
/// UR5 3-24 % less time), not where there are many (kinematics, matrices, the
/// derivatives' terms: there it measured more spills; docs/generator.md). With
/// `by_need` the walk also starts from the divisions, before the outputs: `aba`'s
/// `L D L^T` pivots, which a walk from the outputs left in the last tenth of the
/// function, with a fifth of its time (docs/generator.md).
fn emission_order(
    g: &Graph,
    live: &[bool],
    fused: &Fused,
    outputs: &[u32],
    by_need: bool,
) -> Vec<u32> {
    // Sethi-Ullman numbers on the graph (sharing ignored): the registers a node's
    // subtree needs when its operands are computed most needy first; operands come
    // before their nodes in the graph, so one pass in index order
    let mut need = vec![0u32; g.nodes.len()];
    if by_need {
        for i in (0..g.nodes.len()).filter(|&i| live[i]) {
            need[i] = match g.nodes[i] {
                Node::Const(_) => 0,
                Node::Input(..) => 1,
                _ => {
                    let (ops, n) = operands(g, fused, i as u32);
                    let mut k = ops.map(|o| need[o as usize]);
                    k[..n].sort_unstable_by(|a, b| b.cmp(a));
                    (0..n).map(|j| k[j] + j as u32).max().unwrap_or(0).max(1)
                }
            };
        }
    }
    let mut done = vec![false; g.nodes.len()];
    let mut order = Vec::new();
    // with `by_need`, the divisions (and what they need) first, in trace order: the
    // chain of a factorisation's pivots then starts early and the rest of the function
    // runs beside it, where a walk from the outputs leaves it at the end
    let divisions = (0..g.nodes.len() as u32)
        .filter(|&i| by_need && live[i as usize] && matches!(g.nodes[i as usize], Node::Div(..)));
    for o in divisions.chain(outputs.iter().copied()) {
        let mut stack = vec![(o, false)];
        while let Some((i, expanded)) = stack.pop() {
            if done[i as usize] || !live[i as usize] {
                continue;
            }
            if expanded {
                done[i as usize] = true;
                order.push(i);
            } else {
                stack.push((i, true));
                let (mut ops, n) = operands(g, fused, i);
                if by_need {
                    // the neediest operand first (a stable sort: ties keep operand order)
                    ops[..n].sort_by(|a, b| need[*b as usize].cmp(&need[*a as usize]));
                }
                for &k in ops[..n].iter().rev() {
                    if !done[k as usize] {
                        stack.push((k, false));
                    }
                }
            }
        }
    }
    order
}

/// The body of a generated function: destructured inputs, one assignment per live
/// operation in `emission_order` (its locals declared in groups, [`declared_in_groups`]),
/// each output entry written right after the assignment of its value (the rest, constants
/// and inputs, at the end); then, for a function with an
/// [`Epilogue`](udq_runtime::functions::Epilogue), the one call into the runtime for it
/// (the operation counts include the epilogue's). No loops, no indexing but an output
/// array's at a constant index (checked when compiled), no allocation, no panics in the
/// body.
pub fn function_tokens(
    t: &Traced,
    n: usize,
    doc: &str,
    rt: &TokenStream,
) -> (TokenStream, OpCount) {
    let g: &Graph = &t.graph;
    let all = t.output_values();
    let live = g.live(&all);
    let ops = t.op_count(n);
    let (fused, live) = fuse_multiply_adds(g, &live, &all);

    // sin / cos pairs of the same argument
    let mut trig: HashMap<u32, (Option<u32>, Option<u32>)> = HashMap::new();
    for (i, node) in g.nodes.iter().enumerate() {
        if !live[i] {
            continue;
        }
        match *node {
            Node::Sin(a) => trig.entry(a).or_default().0 = Some(i as u32),
            Node::Cos(a) => trig.entry(a).or_default().1 = Some(i as u32),
            _ => {}
        }
    }

    let mut names: HashMap<u32, Ident> = HashMap::new();
    let mut next = 0usize;
    let mut fresh = || {
        next += 1;
        format_ident!("t{}", next)
    };
    let operand = |id: u32, names: &HashMap<u32, Ident>| -> TokenStream {
        match g.nodes[id as usize] {
            Node::Const(b) => constant_tokens(f64::from_bits(b)),
            Node::Input(k, i) => {
                let id = input_ident(k, i);
                quote!(#id)
            }
            _ => {
                let id = &names[&id];
                quote!(#id)
            }
        }
    };

    let mut stmts = Vec::new();

    // All sines and cosines in one `S::sin_cos_array` call (which f64 vectorises), when
    // every argument is an input or a constant times an input (the joint half-angles).
    let mut args: Vec<u32> = Vec::new();
    for (i, node) in g.nodes.iter().enumerate() {
        if let (true, Node::Sin(a) | Node::Cos(a)) = (live[i], *node) {
            if !args.contains(&a) {
                args.push(a);
            }
        }
    }
    let simple = |a: u32| match g.nodes[a as usize] {
        Node::Input(..) => true,
        Node::Mul(x, y) => matches!(
            (g.nodes[x as usize], g.nodes[y as usize]),
            (Node::Const(_), Node::Input(..)) | (Node::Input(..), Node::Const(_))
        ),
        _ => false,
    };
    if args.len() >= 2 && args.iter().all(|&a| simple(a)) {
        for &a in &args {
            if let Node::Mul(x, y) = g.nodes[a as usize] {
                let (x, y) = (operand(x, &names), operand(y, &names));
                let name = fresh();
                names.insert(a, name.clone());
                stmts.push(quote!(let #name = #x * #y;));
            }
        }
        let arg_tokens: Vec<TokenStream> = args.iter().map(|&a| operand(a, &names)).collect();
        let (mut sp, mut cp) = (Vec::new(), Vec::new());
        for &a in &args {
            let (s, c) = trig[&a];
            for (slot, pats) in [(s, &mut sp), (c, &mut cp)] {
                match slot {
                    Some(id) => {
                        let n = fresh();
                        names.insert(id, n.clone());
                        pats.push(quote!(#n));
                    }
                    None => pats.push(quote!(_)),
                }
            }
        }
        stmts.push(quote!(let ([#(#sp),*], [#(#cp),*]) = S::sin_cos_array([#(#arg_tokens),*]);));
    }

    let order = emission_order(g, &live, &fused, &all, all.len() <= n);
    // each output entry by the value it holds: written right after the statement that
    // computes that value (an entry computed early and written at the end would be live,
    // and so spilled, in between)
    let mut slots: HashMap<u32, Vec<(Ident, usize)>> = HashMap::new();
    for o in &t.outputs {
        for (k, &v) in o.values.iter().enumerate() {
            slots
                .entry(v)
                .or_default()
                .push((format_ident!("{}", o.name), k));
        }
    }
    let mut written = vec![false; g.nodes.len()];
    let mut write_now = |id: u32, name: &Ident, body: &mut Vec<(Vec<Ident>, TokenStream)>| {
        for (out, k) in slots.get(&id).into_iter().flatten() {
            body.push((Vec::new(), entry_write(out, *k, &quote!(#name))));
        }
        written[id as usize] = true;
    };
    // the straight-line body: the names each statement assigns, and the assignment
    let mut body: Vec<(Vec<Ident>, TokenStream)> = Vec::new();
    for i in order {
        let node = &g.nodes[i as usize];
        if !live[i as usize] || names.contains_key(&i) {
            continue;
        }
        match *node {
            Node::Const(_) | Node::Input(..) => {}
            Node::Sin(a) | Node::Cos(a) => {
                let (s, c) = trig[&a];
                let x = operand(a, &names);
                match (s, c) {
                    (Some(s), Some(c)) => {
                        let (sn, cn) = (fresh(), fresh());
                        names.insert(s, sn.clone());
                        names.insert(c, cn.clone());
                        body.push((
                            vec![sn.clone(), cn.clone()],
                            quote!((#sn, #cn) = S::sin_cos(#x);),
                        ));
                        write_now(s, &sn, &mut body);
                        write_now(c, &cn, &mut body);
                    }
                    (Some(s), None) => {
                        let sn = fresh();
                        names.insert(s, sn.clone());
                        body.push((vec![sn.clone()], quote!(#sn = S::sin(#x);)));
                        write_now(s, &sn, &mut body);
                    }
                    (None, Some(c)) => {
                        let cn = fresh();
                        names.insert(c, cn.clone());
                        body.push((vec![cn.clone()], quote!(#cn = S::cos(#x);)));
                        write_now(c, &cn, &mut body);
                    }
                    (None, None) => {}
                }
            }
            _ => {
                let expr = match (fused.get(&i), *node) {
                    (Some(&(x, y, c, form)), _) => {
                        let (x, y, c) =
                            (operand(x, &names), operand(y, &names), operand(c, &names));
                        match form {
                            MulAdd::Plus => quote!(S::mul_add(#x, #y, #c)),
                            MulAdd::MinusProduct => quote!(S::mul_add(-#x, #y, #c)),
                            MulAdd::MinusSum => quote!(S::mul_add(#x, #y, -#c)),
                        }
                    }
                    (None, node) => match node {
                        Node::Add(a, b) => {
                            let (a, b) = (operand(a, &names), operand(b, &names));
                            quote!(#a + #b)
                        }
                        Node::Sub(a, b) => {
                            let (a, b) = (operand(a, &names), operand(b, &names));
                            quote!(#a - #b)
                        }
                        Node::Mul(a, b) => {
                            let (a, b) = (operand(a, &names), operand(b, &names));
                            quote!(#a * #b)
                        }
                        Node::Div(a, b) => {
                            let (a, b) = (operand(a, &names), operand(b, &names));
                            quote!(#a / #b)
                        }
                        Node::Neg(a) => {
                            let a = operand(a, &names);
                            quote!(-#a)
                        }
                        Node::Sqrt(a) => {
                            let a = operand(a, &names);
                            quote!(S::sqrt(#a))
                        }
                        _ => unreachable!(),
                    },
                };
                let name = fresh();
                names.insert(i, name.clone());
                body.push((vec![name.clone()], quote!(#name = #expr;)));
                write_now(i, &name, &mut body);
            }
        }
    }
    stmts.extend(declared_in_groups(body));

    // inputs: destructure the used entries, `_` for the rest
    let mut params = Vec::new();
    let mut destructure = Vec::new();
    for &k in &t.inputs {
        let arg = format_ident!("{}", k.name());
        let pats: Vec<TokenStream> = (0..n as u16)
            .map(|i| {
                let used = g
                    .nodes
                    .iter()
                    .enumerate()
                    .any(|(j, nd)| live[j] && *nd == Node::Input(k, i));
                if used {
                    let id = input_ident(k, i);
                    quote!(#id)
                } else {
                    quote!(_)
                }
            })
            .collect();
        let n_lit = proc_macro2::Literal::usize_unsuffixed(n);
        params.push(quote!(#arg: &[S; #n_lit]));
        if pats.iter().any(|p| p.to_string() != "_") {
            destructure.push(quote!(let [#(#pats),*] = *#arg;));
        }
    }
    let mut writes = Vec::new();
    let mut values = Vec::new();
    for o in &t.outputs {
        let name = format_ident!("{}", o.name);
        let len = proc_macro2::Literal::usize_unsuffixed(o.values.len());
        params.push(if o.name == crate::trace::TERMS {
            quote!(#name: &mut [core::mem::MaybeUninit<S>; #len])
        } else {
            quote!(#name: &mut [S; #len])
        });
        let vals: Vec<TokenStream> = o.values.iter().map(|&v| operand(v, &names)).collect();
        values.push((name, len, vals));
    }
    // the entries not written in the body (constants, inputs, the sines and cosines of
    // `sin_cos_array`): a whole array at once where none was, else entry by entry
    // (`terms` entry by entry always: every one must be written, see `call_tokens`)
    for ((name, _, vals), o) in values.iter().zip(&t.outputs) {
        if o.name != crate::trace::TERMS && o.values.iter().all(|&v| !written[v as usize]) {
            writes.push(quote!(*#name = [#(#vals),*];));
            continue;
        }
        for (k, (&v, val)) in o.values.iter().zip(vals).enumerate() {
            if !written[v as usize] {
                writes.push(entry_write(name, k, val));
            }
        }
    }
    let mut epilogue_note = String::new();
    if let Some(e) = t.epilogue {
        let ops = crate::trace::epilogue_op_count(e, n);
        let kernels: Vec<String> = Kernel::of(e)
            .iter()
            .map(|k| format!("`{}_n`", k.name()))
            .collect();
        epilogue_note = format!(
            " Of these, {} adds, {} muls and {} negs are the runtime's {} at the end \
             (`Epilogue::{e:?}`), the rest straight-line code.",
            ops.adds,
            ops.muls,
            ops.negs,
            kernels.join(" and ")
        );
    }
    // the public function takes the table entry's outputs (the traced part may write
    // `terms` in their place)
    let entry = udq_runtime::functions::find(t.name).expect("traced from the table");
    let mut pub_params = params[..t.inputs.len()].to_vec();
    for o in entry.outputs {
        let name = format_ident!("{}", o.name);
        let len = proc_macro2::Literal::usize_unsuffixed(o.shape.len(n));
        pub_params.push(quote!(#name: &mut [S; #len]));
    }
    let fname = format_ident!("{}", t.name);
    let traced = traced_ident(t.name);
    let counts = format!(
        "Operations: {} adds, {} muls, {} divs, {} negs, {} sin_cos, {} sqrt.{epilogue_note}",
        ops.adds, ops.muls, ops.divs, ops.negs, ops.sincos, ops.sqrts
    );
    let args: Vec<Ident> = t
        .inputs
        .iter()
        .map(|k| format_ident!("{}", k.name()))
        .chain(entry.outputs.iter().map(|o| format_ident!("{}", o.name)))
        .collect();
    let call = call_tokens(t, n, rt, &quote!(S), &args, |k, n, args| {
        let path = k.fixed_path(rt);
        quote!(#path::<S, #n>(#args))
    });
    let traced_doc = format!(
        "The traced part of [`{}`], inlined into it and into the lane kernels.",
        t.name
    );
    let tokens = quote! {
        #[doc = #doc]
        #[doc = ""]
        #[doc = #counts]
        #[inline]
        pub fn #fname<S: #rt::Scalar>(#(#pub_params),*) {
            #call
        }

        #[doc = #traced_doc]
        #[inline(always)]
        #[allow(clippy::all, unused_variables, non_snake_case)]
        fn #traced<S: #rt::Scalar>(#(#params),*) {
            #(#destructure)*
            #(#stmts)*
            #(#writes)*
        }
    };
    (tokens, ops)
}

/// The statement writing `value` into entry `k` of the output `out`: `out[k] = value;`,
/// or for the epilogue's [`TERMS`](crate::trace::TERMS), which starts uninitialised,
/// `terms[k] = MaybeUninit::new(value);`.
fn entry_write(out: &Ident, k: usize, value: &TokenStream) -> TokenStream {
    let k = proc_macro2::Literal::usize_unsuffixed(k);
    if out == crate::trace::TERMS {
        quote!(#out[#k] = core::mem::MaybeUninit::new(#value);)
    } else {
        quote!(#out[#k] = #value;)
    }
}

/// How many locals one `let` declares (see [`declared_in_groups`]).
const LOCALS_PER_LET: usize = 128;

/// The body's assignments, each group of [`LOCALS_PER_LET`] locals declared by one `let`
/// ahead of the group (`let (t1, t2, ..);`, then `t1 = ..;`): every `let` opens a
/// lexical scope nested in the one before, and thousands of nested scopes overflow the
/// stack of LLVM's DWARF writer in a debug build (it recurses once per scope). Declared
/// in groups, the depth is the statement count / 128 and the optimised code the same
/// (each local is still assigned exactly once).
fn declared_in_groups(body: Vec<(Vec<Ident>, TokenStream)>) -> Vec<TokenStream> {
    let mut out = Vec::new();
    let mut group: Vec<Ident> = Vec::new();
    let mut assigns: Vec<TokenStream> = Vec::new();
    let mut flush = |group: &mut Vec<Ident>, assigns: &mut Vec<TokenStream>| {
        if !group.is_empty() {
            out.push(quote!(let (#(#group,)*);));
            out.append(assigns);
            group.clear();
        }
    };
    for (names, stmt) in body {
        if group.len() + names.len() > LOCALS_PER_LET {
            flush(&mut group, &mut assigns);
        }
        group.extend(names);
        assigns.push(stmt);
    }
    flush(&mut group, &mut assigns);
    out
}

/// The name of a function's traced part (`rnea_traced`): everything before its
/// [`Epilogue`](udq_runtime::functions::Epilogue), written once per function and inlined
/// into the public function and the lane kernels.
pub fn traced_ident(name: &str) -> Ident {
    format_ident!("{}_traced", name)
}

/// A runtime kernel that an [`Epilogue`] calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// The derivatives' passes tip to base (`dynamics::sweep::derivative_sweep`),
    /// for an epilogue with `terms`.
    DerivativeSweep,
    /// `out = -a b` (`algebra::dense::neg_product`), for `Epilogue::products`.
    NegProduct,
}

impl Kernel {
    /// The kernels epilogue `e` calls, in order.
    pub fn of(e: Epilogue) -> Vec<Kernel> {
        let mut k = Vec::new();
        if e.terms(1).is_some() {
            k.push(Kernel::DerivativeSweep);
        }
        if !e.products().0.is_empty() {
            k.push(Kernel::NegProduct);
        }
        k
    }

    /// Its name in the runtime: the generic function, which takes `n` first; the one for
    /// a fixed `N`, not inlined, is this with `_n`.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::DerivativeSweep => "derivative_sweep",
            Kernel::NegProduct => "neg_product",
        }
    }

    fn module(self, rt: &TokenStream) -> TokenStream {
        match self {
            Kernel::DerivativeSweep => quote!(#rt::dynamics::sweep),
            Kernel::NegProduct => quote!(#rt::algebra::dense),
        }
    }

    /// The path of the generic function (`n` its first argument).
    pub fn generic_path(self, rt: &TokenStream) -> TokenStream {
        let (module, name) = (self.module(rt), format_ident!("{}", self.name()));
        quote!(#module::#name)
    }

    /// The path of the function for a fixed `N` (`::<S, N>`), not inlined.
    pub fn fixed_path(self, rt: &TokenStream) -> TokenStream {
        let (module, name) = (self.module(rt), format_ident!("{}_n", self.name()));
        quote!(#module::#name)
    }
}

/// A call of function `t`'s traced part on the arrays named `args` (inputs, then the
/// table entry's outputs, all references to `[S; len]`), followed by its [`Epilogue`] if
/// it has one: `kernel(k, n, args)` writes the tokens of a call of kernel `k` for `n`
/// joints on `args` (`terms` and the products' operands `termK` are locals here, the
/// outputs the named arrays). `scalar` names the scalar type.
pub fn call_tokens(
    t: &Traced,
    n: usize,
    rt: &TokenStream,
    scalar: &TokenStream,
    args: &[Ident],
    kernel: impl Fn(Kernel, &proc_macro2::Literal, TokenStream) -> TokenStream,
) -> TokenStream {
    let traced = traced_ident(t.name);
    let Some(e) = t.epilogue else {
        return quote!(#traced::<#scalar>(#(#args),*););
    };
    // the products' operands and `terms` in locals (the traced part, or the sweep, write
    // them there), the rest of the outputs in place; then the sweep, then one product
    // per operand, into its output
    let (products, by) = e.products();
    let (ins, outs) = args.split_at(t.inputs.len());
    let len = proc_macro2::Literal::usize_unsuffixed(n * n);
    let n_lit = proc_macro2::Literal::usize_unsuffixed(n);
    let zero = quote!(<#scalar as #rt::Scalar>::zero());
    let operand = |j: usize| format_ident!("term{}", j);
    let mut locals: Vec<TokenStream> = products
        .iter()
        .map(|&j| {
            let local = operand(j);
            quote!(let mut #local = [#zero; #len];)
        })
        .collect();
    let target = |j: usize| {
        if products.contains(&j) {
            let local = operand(j);
            quote!(&mut #local)
        } else {
            let o = &outs[j];
            quote!(#o)
        }
    };
    let mut calls = Vec::new();
    let traced_args: Vec<TokenStream> = match e.terms(n) {
        Some(terms_len) => {
            // uninitialised (zeroed, it was a `memset` of 50 n scalars per call), and
            // taken as initialised once the traced part has written it: its `terms`
            // writes are every entry (`function_tokens` writes each output entry,
            // tests/generated.rs checks the indices)
            let terms_len = proc_macro2::Literal::usize_unsuffixed(terms_len);
            locals.push(quote!(
                let mut terms = [core::mem::MaybeUninit::<#scalar>::uninit(); #terms_len];
            ));
            let (t0, t1) = (target(0), target(1));
            let sweep = kernel(Kernel::DerivativeSweep, &n_lit, quote!(terms, #t0, #t1));
            calls.push(quote! {
                // the traced part above writes every entry of `terms` (the generated
                // code's `// SAFETY:` line goes in after pretty-printing, module.rs)
                let terms = unsafe { #rt::interface::assume_written(&mut terms) };
                #sweep
            });
            std::iter::once(quote!(&mut terms))
                .chain((2..outs.len()).map(target))
                .collect()
        }
        None => (0..outs.len()).map(target).collect(),
    };
    let by_arg = &outs[by];
    for &j in products {
        let (local, out) = (operand(j), &outs[j]);
        calls.push(kernel(
            Kernel::NegProduct,
            &n_lit,
            quote!(&*#by_arg, &#local, #out),
        ));
    }
    quote! {
        #(#locals)*
        #traced::<#scalar>(#(#ins,)* #(#traced_args),*);
        #(#calls;)*
    }
}
