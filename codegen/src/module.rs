//! Writing one robot's module: the traced functions, its constants, its constant chain
//! model and the `Kinodynamics` impl.

use crate::graph::OpCount;
use crate::{emit, trace};
use proc_macro2::Ident;
use proc_macro2::TokenStream;
use quote::ToTokens;
use quote::{format_ident, quote};
use sha2::{Digest, Sha256};
use udq_runtime::functions::{Function, FUNCTIONS};
use udq_runtime::{ChainModel, JointKind};

/// What the generated module says about where it came from.
#[derive(Clone, Debug)]
pub struct RobotSpec {
    /// Module and robot name (a lower-case identifier).
    pub name: String,
    /// The URDF as named in the header and in the `URDF` constant: relative to the
    /// manifest or crate, never absolute, so that the module does not depend on where it
    /// was built.
    pub urdf_display: String,
    /// The URDF text (hashed into the header).
    pub urdf_text: String,
    /// The angle snapping the model was read with (named in the header).
    pub snap_angles: Option<f64>,
}

/// How the module is written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModuleOptions {
    /// The path by which generated code names the runtime crate (`udq_runtime` by
    /// default; e.g. `::udq::runtime` for a crate that depends on `udq` alone).
    pub runtime_crate: String,
    /// Whether a build without FMA also gets every function compiled for AVX2 + FMA
    /// (module `scalar_fma`), called by `eval` where the CPU has them (default true;
    /// [`Builder::fma_kernels`](crate::Builder::fma_kernels)).
    pub fma_kernels: bool,
}

impl Default for ModuleOptions {
    fn default() -> Self {
        Self {
            runtime_crate: "udq_runtime".into(),
            fma_kernels: true,
        }
    }
}

/// A generated module.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Pretty-printed Rust source.
    pub code: String,
    /// Operation count per generated function.
    pub op_counts: Vec<(&'static str, OpCount)>,
}

/// Why code could not be generated, with the parser's error as its source.
#[derive(Debug, thiserror::Error)]
pub enum CodegenError {
    /// [`ModuleOptions::runtime_crate`] is not a Rust path.
    #[error("runtime crate path '{path}' is not a Rust path: {source}")]
    RuntimeCrate {
        path: String,
        #[source]
        source: syn::Error,
    },
    /// The emitted module does not parse (a generator bug).
    #[error("generated code for '{robot}' does not parse: {source}")]
    Unparsable {
        robot: String,
        #[source]
        source: syn::Error,
    },
}

/// SHA-256 of a text, as hex.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn limits_tokens(model: &ChainModel, rt: &TokenStream) -> Vec<TokenStream> {
    model
        .joints
        .iter()
        .map(|j| {
            let l = j.limits;
            let (lo, hi, v, e) = (
                emit::f64_value_tokens(l.lower),
                emit::f64_value_tokens(l.upper),
                emit::f64_value_tokens(l.velocity),
                emit::f64_value_tokens(l.effort),
            );
            quote!(#rt::JointLimits { lower: #lo, upper: #hi, velocity: #v, effort: #e })
        })
        .collect()
}

fn kind_tokens(k: JointKind, rt: &TokenStream) -> TokenStream {
    match k {
        JointKind::Revolute => quote!(#rt::JointKind::Revolute),
        JointKind::Continuous => quote!(#rt::JointKind::Continuous),
        JointKind::Prismatic => quote!(#rt::JointKind::Prismatic),
    }
}

/// One arm of the generated `eval`: the arguments of table entry `f` checked and given
/// fixed sizes, then its generated function called.
fn eval_arm(f: &Function, n: usize, rt: &TokenStream, fma: bool) -> TokenStream {
    let variant = format_ident!("{}", format!("{:?}", f.id));
    let fname = format_ident!("{}", f.name);
    let nl = proc_macro2::Literal::usize_unsuffixed(n);
    let ins: Vec<Ident> = f
        .inputs
        .iter()
        .map(|k| format_ident!("{}", k.name()))
        .collect();
    let in_names: Vec<&str> = f.inputs.iter().map(|k| k.name()).collect();
    let outs: Vec<Ident> = (0..f.outputs.len())
        .map(|k| format_ident!("o{}", k))
        .collect();
    let out_names: Vec<&str> = f.outputs.iter().map(|o| o.name).collect();
    let out_lens: Vec<proc_macro2::Literal> = f
        .outputs
        .iter()
        .map(|o| proc_macro2::Literal::usize_unsuffixed(o.shape.len(n)))
        .collect();
    let name = f.name;
    let massless = f.singular.map(|_| {
        quote! {
            if let Some(first_joint) = MASSLESS_FROM {
                return Err(#rt::EvalError::Massless { function: #name, first_joint, dof: DOF });
            }
        }
    });
    let check = f.singular.map(|what| {
        quote! {
            if !(#(#rt::all_finite(#outs))&&*) {
                return Err(#rt::EvalError::Singular { what: #what });
            }
        }
    });
    let args = quote!(#(#ins,)* #(#outs),*);
    let call = if fma {
        quote! {
            #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
            {
                if #rt::lanes::fma_kernels() {
                    // SAFETY: fma_kernels() is true only where the CPU has AVX2 and FMA
                    unsafe { scalar_fma::#fname(#args) }
                } else {
                    plain::#fname(#args)
                }
            }
            #[cfg(not(all(target_arch = "x86_64", not(target_feature = "fma"))))]
            plain::#fname(#args);
        }
    } else {
        quote!(plain::#fname(#args);)
    };
    quote! {
        #rt::FunctionId::#variant => {
            let (&[#(#ins),*], [#(#outs),*]) = (inputs, outputs) else {
                return Err(f.spec().arity_error(arity.0, arity.1));
            };
            #(let #ins = #rt::input_array::<#nl>(#in_names, #ins)?;)*
            #(let #outs = #rt::output_array::<#out_lens>(#out_names, #outs)?;)*
            #massless
            #call
            #check
        }
    }
}

/// The argument names of table entry `name`, inputs then outputs, and its outputs'
/// lengths for an `n`-joint chain: what each per-function wrapper (plain, FMA, lanes)
/// spells out.
fn entry_signature(name: &str, n: usize) -> (Vec<Ident>, Vec<Ident>, Vec<proc_macro2::Literal>) {
    let f = FUNCTIONS
        .iter()
        .find(|f| f.name == name)
        .expect("traced from the table");
    let ins = f
        .inputs
        .iter()
        .map(|k| format_ident!("{}", k.name()))
        .collect();
    let outs = f
        .outputs
        .iter()
        .map(|o| format_ident!("{}", o.name))
        .collect();
    let lens = f
        .outputs
        .iter()
        .map(|o| proc_macro2::Literal::usize_unsuffixed(o.shape.len(n)))
        .collect();
    (ins, outs, lens)
}

/// The instruction sets generated modules compile lane kernels for: module name, lanes,
/// target features, and the `Isa` variant that selects them.
const LANE_ISAS: [(&str, usize, &str, &str); 2] = [
    ("lanes_avx2", 4, "avx2,fma", "Avx2"),
    ("lanes_avx512", 8, "avx512f,fma", "Avx512"),
];

/// The module-local `derivative_sweep_n` of the lane and FMA kernel modules (scalar
/// `V`): the derivatives' passes tip to base, out of line and compiled for `features`
/// (a generic function left out of line by the caller would be compiled without them).
fn sweep_kernel(rt: &TokenStream, features: &str) -> TokenStream {
    quote! {
        /// The derivatives' passes tip to base on `V`, out of line and compiled for
        /// these features (a generic function left out of line by the caller would be
        /// compiled without them).
        #[inline(never)]
        #[target_feature(enable = #features)]
        fn derivative_sweep_n<const N: usize>(terms: &mut [V], dq: &mut [V], dqd: &mut [V]) {
            #rt::dynamics::sweep::derivative_sweep::<V>(N, terms, dq, dqd)
        }
    }
}

/// One module of lane kernels per instruction set (x86-64 only): for every traced
/// function, a `#[target_feature]` function that gathers `L` states from row-major
/// blocks into `Lanes<L>`, runs the function's traced part (inlined, so compiled for
/// those features) and its epilogue on them, and scatters the results back; and `eval`,
/// the dispatch on the table entry.
fn lane_kernels(traced: &[trace::Traced], n: usize, rt: &TokenStream) -> TokenStream {
    let nl = proc_macro2::Literal::usize_unsuffixed(n);
    let modules = LANE_ISAS.iter().map(|&(module, lanes, features, _)| {
        let sweep = sweep_kernel(rt, features);
        let module = format_ident!("{}", module);
        let lane_ty = quote!(V);
        let isa_arg = format_ident!("{}", module.to_string().trim_start_matches("lanes_"));
        let doc = format!(
            "Lane kernels for `{features}`: {lanes} states per call. Callers must check that \
             the CPU has these features (`Isa::available`)."
        );
        let kernels = traced.iter().map(|t| {
            let fname = format_ident!("{}", t.name);
            let (ins, outs, lens) = entry_signature(t.name, n);
            let lane_outs: Vec<Ident> = outs.iter().map(|o| format_ident!("{}_lanes", o)).collect();
            let args: Vec<Ident> = ins.iter().chain(&lane_outs).cloned().collect();
            let call = emit::call_tokens(t, n, rt, &lane_ty, &args, |k, n, args| match k {
                // out of line, compiled for the module's features (see below)
                emit::Kernel::DerivativeSweep => quote!(derivative_sweep_n::<#n>(#args)),
                emit::Kernel::NegProduct => {
                    let path = k.generic_path(rt);
                    quote!(#path::<#lane_ty>(#n, #args))
                }
            });
            let doc = format!("[`{}`](super::{}) on {lanes} states.", t.name, t.name);
            quote! {
                #[doc = #doc]
                #[inline(never)]
                #[target_feature(enable = #features)]
                fn #fname(inputs: &[&[f64]], outputs: &mut [&mut [f64]]) {
                    let (&[#(#ins),*], [#(#outs),*]) = (inputs, outputs) else { return };
                    #(let #ins = &V::gather::<#nl>(#ins);)*
                    #(let #lane_outs = &mut [<V as #rt::Scalar>::zero(); #lens];)*
                    #call
                    #(V::scatter(#lane_outs, #outs);)*
                }
            }
        });
        let arms = FUNCTIONS.iter().map(|f| {
            let variant = format_ident!("{}", format!("{:?}", f.id));
            let fname = format_ident!("{}", f.name);
            quote!(#rt::FunctionId::#variant => #fname(inputs, outputs),)
        });
        quote! {
            #[doc = #doc]
            #[cfg(target_arch = "x86_64")]
            #[allow(clippy::all, unused_variables, non_snake_case)]
            mod #module {
                use super::*;
                #rt::__lane_type!(#isa_arg);
                #sweep
                #(#kernels)*
                /// Function `f` on the states of row-major blocks of at most the lane
                /// count (checked by the caller, `lanes::lane_rows`).
                #[target_feature(enable = #features)]
                pub(super) fn eval(f: #rt::FunctionId, inputs: &[&[f64]], outputs: &mut [&mut [f64]]) {
                    match f {
                        #(#arms)*
                    }
                }
            }
        }
    });
    quote!(#(#modules)*)
}

/// The `f64` instances of the generated functions that `eval` calls, each out of line
/// (`#[inline(never)]`, compiled once, in the generated crate). Called directly, the
/// `#[inline]` generic functions would all be inlined into `eval`: one function of
/// several hundred KB of machine code, which LLVM's passes take far longer to compile
/// than the functions apart (docs/speed.md, "Build time").
fn plain_instances(traced: &[trace::Traced], n: usize) -> TokenStream {
    let nl = proc_macro2::Literal::usize_unsuffixed(n);
    let fns = traced.iter().map(|t| {
        let fname = format_ident!("{}", t.name);
        let (ins, outs, lens) = entry_signature(t.name, n);
        let doc = format!("[`{}`](super::{}) on `f64`.", t.name, t.name);
        quote! {
            #[doc = #doc]
            #[inline(never)]
            pub(super) fn #fname(#(#ins: &[f64; #nl],)* #(#outs: &mut [f64; #lens]),*) {
                super::#fname::<f64>(#(#ins,)* #(#outs),*)
            }
        }
    });
    quote! {
        /// The `f64` instances `eval` calls, out of line.
        #[allow(clippy::all)]
        mod plain {
            #(#fns)*
        }
    }
}

/// The single-call kernels of a build without FMA (x86-64 only): every traced function
/// once more, on the scalar `V` whose `mul_add` is one fused multiply-add, compiled for
/// AVX2 + FMA, and called by `eval` where [`fma_kernels`](udq_runtime::lanes::fma_kernels)
/// says the CPU has them. So a default build (no `target-cpu` flag) gets the fused code
/// that a native build compiles by itself; a native build has no such module.
fn scalar_fma_kernels(traced: &[trace::Traced], n: usize, rt: &TokenStream) -> TokenStream {
    const FEATURES: &str = "avx2,fma";
    let sweep = sweep_kernel(rt, FEATURES);
    let nl = proc_macro2::Literal::usize_unsuffixed(n);
    let kernels = traced.iter().map(|t| {
        let fname = format_ident!("{}", t.name);
        let (ins, outs, lens) = entry_signature(t.name, n);
        let args: Vec<Ident> = ins.iter().chain(&outs).cloned().collect();
        let call = emit::call_tokens(t, n, rt, &quote!(V), &args, |k, n, args| {
            let name = format_ident!("{}_n", k.name());
            quote!(#name::<#n>(#args))
        });
        let doc = format!(
            "[`{}`](super::{}) compiled for `{FEATURES}`.",
            t.name, t.name
        );
        quote! {
            #[doc = #doc]
            #[inline(never)]
            #[target_feature(enable = #FEATURES)]
            pub(super) fn #fname(#(#ins: &[f64; #nl],)* #(#outs: &mut [f64; #lens]),*) {
                #(let #ins = V::cast(#ins);)*
                #(let #outs = V::cast_mut(#outs);)*
                #call
            }
        }
    });
    let doc = format!(
        "Single-call kernels for `{FEATURES}`, in a build without FMA: `eval` calls them where \
         the CPU has these features (`lanes::fma_kernels`)."
    );
    quote! {
        #[doc = #doc]
        #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
        #[allow(clippy::all, unused_variables, non_snake_case, dead_code)]
        mod scalar_fma {
            use super::*;
            #rt::__lane_type!(fma1);
            /// `out = -a b` (n x n, row-major), an epilogue's product, compiled for
            /// these features: one copy shared by the kernels, out of line like the
            /// plain code's `dense::neg_product_n`.
            #[inline(never)]
            #[target_feature(enable = #FEATURES)]
            fn neg_product_n<const N: usize>(a: &[V], b: &[V], out: &mut [V]) {
                #rt::algebra::dense::neg_product::<V>(N, a, b, out)
            }
            #sweep
            #(#kernels)*
        }
    }
}

/// The `eval_rows` of the generated `Kinodynamics` impl: the lane kernels of the widest
/// instruction set the CPU has, else the scalar code state by state.
fn eval_rows_tokens(rt: &TokenStream) -> TokenStream {
    let arms = LANE_ISAS.iter().map(|&(module, lanes, _, isa)| {
        let module = format_ident!("{}", module);
        let isa = format_ident!("{}", isa);
        let ll = proc_macro2::Literal::usize_unsuffixed(lanes);
        quote! {
            #[cfg(target_arch = "x86_64")]
            #rt::lanes::Isa::#isa => {
                // SAFETY: Isa::current() names only an instruction set the CPU has
                #rt::batch::lane_rows(f.spec(), DOF, #ll, inputs, outputs, failed, |i, o| unsafe {
                    #module::eval(f, i, o)
                })
            }
        }
    });
    quote! {
        fn massless_from(&self) -> Option<usize> { MASSLESS_FROM }
        fn eval_rows(
            &mut self,
            f: #rt::FunctionId,
            inputs: &[&[f64]],
            outputs: &mut [&mut [f64]],
            failed: &mut dyn FnMut(usize, #rt::EvalError),
        ) -> Result<(), #rt::EvalError> {
            #rt::batch::check_massless(f.spec(), DOF, MASSLESS_FROM)?;
            match #rt::lanes::Isa::current() {
                #(#arms)*
                _ => #rt::batch::scalar_rows(self, f, inputs, outputs, failed),
            }
        }
    }
}

fn trait_impl(n: usize, rt: &TokenStream, fma: bool) -> TokenStream {
    let rows = eval_rows_tokens(rt);
    let arms: Vec<TokenStream> = FUNCTIONS.iter().map(|f| eval_arm(f, n, rt, fma)).collect();
    quote! {
        /// This chain's generated code behind the common interface.
        #[derive(Clone, Copy, Debug, Default)]
        pub struct Robot;

        impl #rt::Kinodynamics for Robot {
            fn dof(&self) -> usize { DOF }
            fn joint_name(&self, i: usize) -> &str { JOINT_NAMES.get(i).copied().unwrap_or("") }
            fn joint_kind(&self, i: usize) -> #rt::JointKind {
                JOINT_KINDS.get(i).copied().unwrap_or(#rt::JointKind::Revolute)
            }
            fn joint_limits(&self, i: usize) -> #rt::JointLimits {
                JOINT_LIMITS.get(i).copied().unwrap_or(#rt::JointLimits {
                    lower: f64::NEG_INFINITY, upper: f64::INFINITY,
                    velocity: f64::INFINITY, effort: f64::INFINITY,
                })
            }
            fn backend(&self) -> #rt::Backend { #rt::Backend::Generated }
            #rows
            #[inline]
            fn eval(
                &mut self,
                f: #rt::FunctionId,
                inputs: &[&[f64]],
                outputs: &mut [&mut [f64]],
            ) -> Result<(), #rt::EvalError> {
                let arity = (inputs.len(), outputs.len());
                match f {
                    #(#arms)*
                }
                Ok(())
            }
        }
    }
}

fn f64s(v: &[f64]) -> Vec<TokenStream> {
    v.iter().map(|&x| emit::f64_value_tokens(x)).collect()
}

fn vec3_tokens(v: [f64; 3], rt: &TokenStream) -> TokenStream {
    let [x, y, z] = [v[0], v[1], v[2]].map(emit::f64_value_tokens);
    quote!(#rt::Vec3 { x: #x, y: #y, z: #z })
}

fn mat3_tokens(m: [[f64; 3]; 3]) -> TokenStream {
    let rows: Vec<TokenStream> = m
        .iter()
        .map(|r| {
            let e = f64s(r);
            quote!([#(#e),*])
        })
        .collect();
    quote!([#(#rows),*])
}

fn transform_tokens(t: &udq_runtime::algebra::Transform<f64>, rt: &TokenStream) -> TokenStream {
    let rot = mat3_tokens(t.rot.m);
    let trans = vec3_tokens(t.trans.to_array(), rt);
    quote!(#rt::algebra::Transform { rot: #rt::algebra::Mat3 { m: #rot }, trans: #trans })
}

/// The chain model as a `ConstChain` literal: every value the generic path needs, so that
/// nothing reads the URDF at run time.
fn model_tokens(model: &ChainModel, rt: &TokenStream) -> TokenStream {
    let p = &model.params;
    let joints: Vec<TokenStream> = model
        .joints
        .iter()
        .zip(&p.joints)
        .zip(&model.bodies)
        .map(|((info, jp), body)| {
            let name = &info.name;
            let kind = kind_tokens(info.kind, rt);
            let l = info.limits;
            let [lo, hi, v, e] = [l.lower, l.upper, l.velocity, l.effort].map(emit::f64_value_tokens);
            let origin = transform_tokens(&jp.origin, rt);
            let axis = vec3_tokens(jp.axis.to_array(), rt);
            let i = &jp.inertia;
            let mass = emit::f64_value_tokens(i.mass);
            let h = vec3_tokens(i.h.to_array(), rt);
            let s = &i.i_o;
            let [xx, yy, zz, xy, xz, yz] = [s.xx, s.yy, s.zz, s.xy, s.xz, s.yz].map(emit::f64_value_tokens);
            let links = &body.links;
            let bmass = emit::f64_value_tokens(body.mass);
            let com = f64s(&body.com);
            let iac = mat3_tokens(body.inertia_about_com);
            quote! {
                #rt::ConstJoint {
                    name: #name,
                    kind: #kind,
                    limits: #rt::JointLimits { lower: #lo, upper: #hi, velocity: #v, effort: #e },
                    origin: #origin,
                    axis: #axis,
                    inertia: #rt::algebra::RigidInertia {
                        mass: #mass,
                        h: #h,
                        i_o: #rt::algebra::Sym3 { xx: #xx, yy: #yy, zz: #zz, xy: #xy, xz: #xz, yz: #yz },
                    },
                    links: &[#(#links),*],
                    mass: #bmass,
                    com: [#(#com),*],
                    inertia_about_com: #iac,
                }
            }
        })
        .collect();
    let (base, tip) = (&model.base, &model.tip);
    let tip_origin = transform_tokens(&p.tip, rt);
    let gravity = vec3_tokens(p.gravity.to_array(), rt);
    let path: Vec<TokenStream> = model
        .urdf_path
        .iter()
        .map(|(a, b)| quote!((#a, #b)))
        .collect();
    let fixed = &model.links_fixed_to_base;
    quote! {
        #rt::ConstChain {
            base: #base,
            tip: #tip,
            joints: &[#(#joints),*],
            tip_origin: #tip_origin,
            gravity: #gravity,
            urdf_path: &[#(#path),*],
            links_fixed_to_base: &[#(#fixed),*],
        }
    }
}

/// The operation count of every generated function for a chain, without emitting code.
pub fn op_counts(params: &udq_runtime::ChainParams<f64>) -> Vec<(&'static str, OpCount)> {
    let n = params.dof();
    trace::trace_all(params)
        .iter()
        .map(|t| (t.name, t.op_count(n)))
        .collect()
}

fn count_tokens(c: &OpCount, rt: &TokenStream) -> TokenStream {
    let (a, m, d, ng, s, q) = (c.adds, c.muls, c.divs, c.negs, c.sincos, c.sqrts);
    quote!(#rt::OpCount { adds: #a, muls: #m, divs: #d, negs: #ng, sincos: #s, sqrts: #q })
}

/// Generates the module for one chain, naming the runtime crate `udq_runtime`.
pub fn generate_module(spec: &RobotSpec, model: &ChainModel) -> Result<Generated, CodegenError> {
    generate_module_with(spec, model, None, &ModuleOptions::default())
}

/// Generates the module for one chain. With angle snapping (`spec.snap_angles`),
/// `as_written` is the same chain read without it: the module then also carries that
/// model and its operation counts (`MODEL_AS_WRITTEN`, `OP_COUNTS_AS_WRITTEN`), so that
/// `udq crosscheck` can report what snapping changed.
pub fn generate_module_with(
    spec: &RobotSpec,
    model: &ChainModel,
    as_written: Option<&ChainModel>,
    opts: &ModuleOptions,
) -> Result<Generated, CodegenError> {
    let rt: TokenStream = syn::parse_str::<syn::Path>(&opts.runtime_crate)
        .map_err(|source| CodegenError::RuntimeCrate {
            path: opts.runtime_crate.clone(),
            source,
        })?
        .to_token_stream();
    let rt = &rt;
    let n = model.dof();
    let traced = trace::trace_all(&model.params);
    let mut fns = Vec::new();
    let mut op_counts = Vec::new();
    for t in &traced {
        let (tokens, ops) = emit::function_tokens(t, n, t.doc, rt);
        fns.push(tokens);
        op_counts.push((t.name, ops));
    }
    let name = &spec.name;
    let urdf = &spec.urdf_display;
    let hash = sha256_hex(&spec.urdf_text);
    let (base, tip) = (&model.base, &model.tip);
    let nl = proc_macro2::Literal::usize_unsuffixed(n);
    let joint_names = model.joint_names();
    let kinds: Vec<TokenStream> = model
        .joints
        .iter()
        .map(|j| kind_tokens(j.kind, rt))
        .collect();
    let limits = limits_tokens(model, rt);
    let model_const = model_tokens(model, rt);
    let massless = match model.massless_from() {
        Some(k) => {
            let k = proc_macro2::Literal::usize_unsuffixed(k);
            quote!(Some(#k))
        }
        None => quote!(None),
    };
    let count_tokens = |c: &OpCount| count_tokens(c, rt);
    let per_fn: Vec<TokenStream> = op_counts
        .iter()
        .map(|(f, c)| {
            let id = format_ident!("{}_OPS", f.to_uppercase());
            let ct = count_tokens(c);
            let doc = format!("Operation count of [`{f}`].");
            quote!(#[doc = #doc] pub const #id: #rt::OpCount = #ct;)
        })
        .collect();
    let table: Vec<TokenStream> = op_counts
        .iter()
        .map(|(f, _)| {
            let id = format_ident!("{}_OPS", f.to_uppercase());
            quote!((#f, #id))
        })
        .collect();
    let n_fns = proc_macro2::Literal::usize_unsuffixed(op_counts.len());
    let as_written_counts = as_written.map(|m| self::op_counts(&m.params));
    let snap_items = {
        let snap = match spec.snap_angles {
            Some(t) => {
                let t = emit::f64_value_tokens(t);
                quote!(Some(#t))
            }
            None => quote!(None),
        };
        let (model_aw, counts_aw) = match (as_written, &as_written_counts) {
            (Some(m), Some(c)) => {
                let mt = model_tokens(m, rt);
                let entries: Vec<TokenStream> = c
                    .iter()
                    .map(|(f, c)| {
                        let ct = count_tokens(c);
                        quote!((#f, #ct))
                    })
                    .collect();
                (quote!(Some(#mt)), quote!(Some([#(#entries),*])))
            }
            _ => (quote!(None), quote!(None)),
        };
        quote! {
            /// The rpy snapping tolerance the model was read with (`None`: the URDF as
            /// written).
            pub const SNAP_ANGLES: Option<f64> = #snap;
            /// With snapping: the chain as the URDF writes it, unsnapped.
            pub const MODEL_AS_WRITTEN: Option<#rt::ConstChain> = #model_aw;
            /// With snapping: what each function would cost on the unsnapped chain.
            pub const OP_COUNTS_AS_WRITTEN: Option<[(&str, #rt::OpCount); #n_fns]> = #counts_aw;
        }
    };
    let gravity: Vec<TokenStream> = model
        .gravity()
        .iter()
        .map(|&g| emit::f64_value_tokens(g))
        .collect();
    let imp = trait_impl(n, rt, opts.fma_kernels);
    let kernels = lane_kernels(&traced, n, rt);
    let fma_kernels = opts.fma_kernels.then(|| scalar_fma_kernels(&traced, n, rt));
    let plain = plain_instances(&traced, n);
    let file = quote! {
        /// The robot's name in the manifest.
        pub const NAME: &str = #name;
        /// The URDF this module was generated from.
        pub const URDF: &str = #urdf;
        /// SHA-256 of that URDF's text.
        pub const URDF_SHA256: &str = #hash;
        pub const BASE: &str = #base;
        pub const TIP: &str = #tip;
        /// Number of movable joints.
        pub const DOF: usize = #nl;
        /// The movable joints, base to tip.
        pub const JOINT_NAMES: [&str; #nl] = [#(#joint_names),*];
        pub const JOINT_KINDS: [#rt::JointKind; #nl] = [#(#kinds),*];
        pub const JOINT_LIMITS: [#rt::JointLimits; #nl] = [#(#limits),*];
        /// The chain model this module was generated from (names, limits, lumped chain
        /// parameters), as data: `ChainModel::from_const(&MODEL)` is the generic path's
        /// model of the same chain.
        pub const MODEL: #rt::ConstChain = #model_const;
        /// The gravity acceleration in the base frame, m/s^2, that the dynamics
        /// functions were generated with (a constant of their code; `MODEL` holds it too).
        pub const GRAVITY: [f64; 3] = [#(#gravity),*];
        /// The first joint from which every body outward has no mass or inertia (`None`:
        /// the mass matrix is regular); forward dynamics then returns
        /// `EvalError::Massless`.
        pub const MASSLESS_FROM: Option<usize> = #massless;
        #(#per_fn)*
        /// Operation count of every generated function.
        pub const OP_COUNTS: [(&str, #rt::OpCount); #n_fns] = [#(#table),*];
        #snap_items
        #(#fns)*
        #imp
        #plain
        #fma_kernels
        #kernels
    };
    let parsed: syn::File = syn::parse2(file).map_err(|source| CodegenError::Unparsable {
        robot: name.to_string(),
        source,
    })?;
    let body = safety_comments(&pack_declarations(&prettyplease::unparse(&parsed)));
    let mut header = format!(
        "// @generated by udq-codegen {}. Do not edit: change the URDF or the manifest and rebuild.\n\
         //\n// robot: {name}\n// urdf:  {urdf}\n// sha256: {hash}\n// base:  {base}\n// tip:   {tip}\n",
        env!("CARGO_PKG_VERSION")
    );
    if let Some(t) = spec.snap_angles {
        header.push_str(&format!(
            "// snap_angles: {t:e} (rpy angles this close to a multiple of pi/2 taken as exact)\n"
        ));
        if let Some(c) = &as_written_counts {
            let total = |v: &[(&str, OpCount)]| -> Vec<String> {
                v.iter()
                    .map(|(f, c)| format!("{f} {}", c.total()))
                    .collect()
            };
            header.push_str(&format!(
                "// operations unsnapped: {}\n",
                total(c).join(", ")
            ));
        }
    }
    let g = model.gravity();
    if g != udq_runtime::model::GRAVITY {
        header.push_str(&format!(
            "// gravity: [{}, {}, {}] m/s^2 in the base frame\n",
            g[0], g[1], g[2]
        ));
    }
    header.push_str(&format!("// joints ({n}):\n"));
    for j in &model.joints {
        header.push_str(&format!("//   {} ({})\n", j.name, j.kind.as_str()));
    }
    header.push_str("// operations per call:      adds    muls  divs  negs sin_cos  sqrt\n");
    for (f, c) in &op_counts {
        header.push_str(&format!(
            "//   {f:<18} {:>10} {:>7} {:>5} {:>5} {:>7} {:>5}\n",
            c.adds, c.muls, c.divs, c.negs, c.sincos, c.sqrts
        ));
    }
    header.push('\n');
    Ok(Generated {
        code: header + &body,
        op_counts,
    })
}

/// The `// SAFETY:` comment of each `unsafe` block the emitter writes, by the start of
/// its line. Token streams carry no comments, so they go in after pretty-printing, one
/// line above the block at its indentation (`codegen/tests/golden.rs` checks that no
/// `unsafe` block of a generated module is without one).
const SAFETY_COMMENTS: [(&str, &str); 3] = [
    (
        "let terms = unsafe {",
        "every entry of `terms` was written above, once each (tests/generated.rs)",
    ),
    (
        "unsafe { scalar_fma::",
        "`lanes::fma_kernels()` found AVX2 and FMA on this CPU",
    ),
    (
        "|i, o| unsafe { lanes_",
        "`Isa::current()` found the kernels' features on this CPU",
    ),
];

/// [`SAFETY_COMMENTS`] into the pretty-printed code.
fn safety_comments(code: &str) -> String {
    let mut out = String::with_capacity(code.len() + 4096);
    for line in code.lines() {
        let t = line.trim_start();
        if let Some((_, why)) = SAFETY_COMMENTS
            .iter()
            .find(|(start, _)| t.starts_with(start))
        {
            out.push_str(&line[..line.len() - t.len()]);
            out.push_str("// SAFETY: ");
            out.push_str(why);
            out.push('\n');
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// prettyplease puts each local of a long `let (t1, t2, ..);` declaration (the emitter's
/// groups of locals, `emit::declared_in_groups`) on a line of its own; this packs them
/// into lines of at most 100 columns. Only that exact shape is touched: a `let (` line,
/// lines of one `tN,` each, and `);`.
fn pack_declarations(code: &str) -> String {
    let lines: Vec<&str> = code.lines().collect();
    let is_local = |l: &str| {
        let t = l.trim();
        t.len() > 2
            && t.starts_with('t')
            && t.ends_with(',')
            && t[1..t.len() - 1].bytes().all(|b| b.is_ascii_digit())
    };
    let mut out = String::with_capacity(code.len());
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.trim() == "let (" {
            let mut j = i + 1;
            while j < lines.len() && is_local(lines[j]) {
                j += 1;
            }
            let indent = &line[..line.len() - line.trim_start().len()];
            if j > i + 1 && j < lines.len() && lines[j].trim() == ");" {
                out.push_str(line);
                out.push('\n');
                let inner = format!("{indent}    ");
                let mut cur = inner.clone();
                for l in &lines[i + 1..j] {
                    let t = l.trim();
                    if cur.len() > inner.len() && cur.len() + 1 + t.len() > 100 {
                        out.push_str(&cur);
                        out.push('\n');
                        cur = inner.clone();
                    }
                    if cur.len() > inner.len() {
                        cur.push(' ');
                    }
                    cur.push_str(t);
                }
                out.push_str(&cur);
                out.push('\n');
                out.push_str(lines[j]);
                out.push('\n');
                i = j + 1;
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
        i += 1;
    }
    out
}
