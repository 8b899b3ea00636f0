//! Reading and writing the reference-case JSON format of `tests/data/README.md`, and
//! evaluating every quantity of that format through a [`Kinodynamics`] implementation.

use serde_json::{json, Map, Value};
use udq_runtime::batch::{eval_batch, BatchError, BatchOptions};
use udq_runtime::{
    ChainModel, DualQuat, EvalError, Function, Input, Kinodynamics, Shape, UnitDualQuat, FUNCTIONS,
};

/// The inputs of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseInput {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau_in: Vec<f64>,
}

/// A problem with a cases file, naming the case and key.
#[derive(Debug, thiserror::Error)]
pub enum CasesError {
    #[error("cases file is not valid JSON: {0}")]
    Json(String),
    #[error("cases file has no \"cases\" array")]
    NoCases,
    #[error("case {case}: missing key \"{key}\"")]
    Missing { case: usize, key: &'static str },
    #[error("case {case}, key \"{key}\": expected an array of {expected} numbers, found {found}")]
    Shape {
        case: usize,
        key: &'static str,
        expected: usize,
        found: String,
    },
    #[error("case {case}, key \"{key}\"[{index}]: not a finite number ({value})")]
    NonFinite {
        case: usize,
        key: &'static str,
        index: usize,
        value: String,
    },
    #[error("case {case}: {source}")]
    Eval {
        case: usize,
        #[source]
        source: EvalError,
    },
}

/// JSON has no NaN or infinity, but Python's `json` writes them as bare `NaN`,
/// `Infinity`, `-Infinity`: turn those tokens into strings so that the reader can name the
/// case and key that holds them, instead of failing with a syntax error.
fn quote_non_finite_tokens(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    let mut in_str = false;
    while i < b.len() {
        let c = b[i];
        if in_str {
            out.push(c as char);
            if c == b'\\' && i + 1 < b.len() {
                out.push(b[i + 1] as char);
                i += 2;
                continue;
            }
            if c == b'"' {
                in_str = false;
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_str = true;
            out.push('"');
            i += 1;
            continue;
        }
        let rest = &text[i..];
        if let Some(tok) = ["-Infinity", "Infinity", "NaN"]
            .into_iter()
            .find(|t| rest.starts_with(t))
        {
            out.push('"');
            out.push_str(tok);
            out.push('"');
            i += tok.len();
            continue;
        }
        // copy one UTF-8 character
        let ch = rest.chars().next().unwrap_or(' ');
        out.push(ch);
        i += ch.len_utf8();
    }
    out
}

fn read_vector(
    case: usize,
    obj: &Value,
    key: &'static str,
    n: usize,
) -> Result<Vec<f64>, CasesError> {
    let v = obj.get(key).ok_or(CasesError::Missing { case, key })?;
    let arr = v.as_array().ok_or_else(|| CasesError::Shape {
        case,
        key,
        expected: n,
        found: "not an array".into(),
    })?;
    if arr.len() != n {
        return Err(CasesError::Shape {
            case,
            key,
            expected: n,
            found: format!("{} entries", arr.len()),
        });
    }
    arr.iter()
        .enumerate()
        .map(|(index, e)| match e.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(CasesError::NonFinite {
                case,
                key,
                index,
                value: e.to_string(),
            }),
        })
        .collect()
}

/// Parses a cases file for a chain of `n` joints (`q`, `qd`, `qdd`, `tau_in` per case).
pub fn parse_cases(text: &str, n: usize) -> Result<(Value, Vec<CaseInput>), CasesError> {
    parse_cases_for(text, n, &[Input::Q, Input::Qd, Input::Qdd, Input::Tau])
}

/// The inputs the functions `fs` read, in [`Input`] order.
pub fn inputs_of(fs: &[&Function]) -> Vec<Input> {
    let mut v: Vec<Input> = fs.iter().flat_map(|f| f.inputs.iter().copied()).collect();
    v.sort();
    v.dedup();
    v
}

/// [`parse_cases`] reading only the inputs `needed` (the others may be absent; they are
/// left empty and not written back).
pub fn parse_cases_for(
    text: &str,
    n: usize,
    needed: &[Input],
) -> Result<(Value, Vec<CaseInput>), CasesError> {
    let doc: Value = serde_json::from_str(&quote_non_finite_tokens(text))
        .map_err(|e| CasesError::Json(e.to_string()))?;
    let cases = doc
        .get("cases")
        .and_then(Value::as_array)
        .ok_or(CasesError::NoCases)?;
    let inputs = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let read = |k: Input| -> Result<Vec<f64>, CasesError> {
                if needed.contains(&k) {
                    read_vector(i, c, k.case_key(), n)
                } else {
                    Ok(Vec::new())
                }
            };
            Ok(CaseInput {
                q: read(Input::Q)?,
                qd: read(Input::Qd)?,
                qdd: read(Input::Qdd)?,
                tau_in: read(Input::Tau)?,
            })
        })
        .collect::<Result<Vec<_>, CasesError>>()?;
    Ok((doc, inputs))
}

impl CaseInput {
    /// The input array of kind `k`.
    pub fn get(&self, k: Input) -> &[f64] {
        match k {
            Input::Q => &self.q,
            Input::Qd => &self.qd,
            Input::Qdd => &self.qdd,
            Input::Tau => &self.tau_in,
        }
    }
}

/// Every output key of the reference format for one case that could be computed, in
/// [`output_keys`] order, and the functions that could not, with why.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseOutput {
    pub values: Vec<(&'static str, Value)>,
    /// `(function, its keys, the error)` for each function that failed at this case.
    pub failed: Vec<(&'static str, Vec<&'static str>, EvalError)>,
}

fn rows_of_col_major(v: &[f64], rows: usize, cols: usize) -> Vec<Vec<f64>> {
    (0..rows)
        .map(|r| (0..cols).map(|c| v[c * rows + r]).collect())
        .collect()
}

/// A pose is written twice: as the 4 x 4 homogeneous matrix under this key, and as the
/// canonical unit dual quaternion (`w >= 0`) under its own key.
const POSE_MATRIX_KEY: &str = "pose_matrix";

/// The output keys of the format, in order: for each function of the table
/// ([`FUNCTIONS`]), the case keys of its outputs (a pose output preceded by
/// `pose_matrix`).
pub fn output_keys() -> Vec<&'static str> {
    let mut keys = Vec::new();
    for o in FUNCTIONS.iter().flat_map(|f| f.outputs) {
        if let Some(k) = o.case_key {
            if o.shape == Shape::Pose {
                keys.push(POSE_MATRIX_KEY);
            }
            keys.push(k);
        }
    }
    keys
}

/// Evaluates every quantity of the format at one case: each function of the table with an
/// output the format has a key for. A function that fails (forward dynamics of a
/// kinematics-only chain, say) leaves its keys out and is listed in `failed`; the others
/// are still computed.
pub fn evaluate(kd: &mut dyn Kinodynamics, c: &CaseInput) -> CaseOutput {
    let n = kd.dof();
    let mut values = Vec::new();
    let mut failed = Vec::new();
    for f in format_functions() {
        let inputs: Vec<&[f64]> = f.inputs.iter().map(|&k| c.get(k)).collect();
        let mut out: Vec<Vec<f64>> = f.output_buffers(n);
        let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
        if let Err(e) = kd.eval(f.id, &inputs, &mut refs) {
            let keys = f.outputs.iter().filter_map(|o| o.case_key).collect();
            failed.push((f.name, keys, e));
            continue;
        }
        let rows: Vec<&[f64]> = out.iter().map(|v| &v[..]).collect();
        push_values(&mut values, f, &rows, n);
    }
    CaseOutput { values, failed }
}

/// The case keys of function `f`'s outputs `out` (one state) with their values.
fn push_values(values: &mut Vec<(&'static str, Value)>, f: &Function, out: &[&[f64]], n: usize) {
    for (o, v) in f.outputs.iter().zip(out) {
        let Some(key) = o.case_key else { continue };
        let value = match o.shape {
            Shape::Pose => {
                let mut x = [0.0; 8];
                x.copy_from_slice(v);
                let x = UnitDualQuat::new_unchecked(DualQuat::from_array(x)).canonical();
                let m4 = x.to_matrix4();
                let rows: Vec<Vec<f64>> = (0..4)
                    .map(|r| (0..4).map(|c| m4[(r, c)]).collect())
                    .collect();
                values.push((POSE_MATRIX_KEY, json!(rows)));
                json!(x.to_array())
            }
            Shape::Twist | Shape::Joints => json!(v),
            Shape::Jacobian => json!(rows_of_col_major(v, 6, n)),
            Shape::JointMatrix => json!(v.chunks(n.max(1)).collect::<Vec<_>>()),
        };
        values.push((key, value));
    }
}

/// The functions of the table that have a key in the reference format, in table order.
pub fn format_functions() -> Vec<&'static Function> {
    FUNCTIONS
        .iter()
        .filter(|f| f.outputs.iter().any(|o| o.case_key.is_some()))
        .collect()
}

/// Evaluates the functions `fs` at every case through the batch path
/// ([`eval_batch`], SIMD lanes on generated code, `opts.threads` threads): the same
/// values and the same failures as [`evaluate_all`] restricted to `fs`, one call per
/// function for all the cases.
pub fn evaluate_batch<K: Kinodynamics + Clone + Send>(
    kd: &mut K,
    cases: &[CaseInput],
    fs: &[&'static Function],
    opts: &BatchOptions,
) -> Vec<CaseOutput> {
    let n = kd.dof();
    let mut outputs: Vec<CaseOutput> = cases
        .iter()
        .map(|_| CaseOutput {
            values: Vec::new(),
            failed: Vec::new(),
        })
        .collect();
    for f in fs {
        let inputs: Vec<Vec<f64>> = f
            .inputs
            .iter()
            .map(|&k| {
                cases
                    .iter()
                    .flat_map(|c| c.get(k).iter().copied())
                    .collect()
            })
            .collect();
        let ins: Vec<&[f64]> = inputs.iter().map(|v| &v[..]).collect();
        let mut out: Vec<Vec<f64>> = f
            .outputs
            .iter()
            .map(|o| vec![0.0; cases.len() * o.shape.len(n)])
            .collect();
        let result = {
            let mut refs: Vec<&mut [f64]> = out.iter_mut().map(|v| &mut v[..]).collect();
            eval_batch(kd, f.id, &ins, &mut refs, opts)
        };
        let keys: Vec<&'static str> = f.outputs.iter().filter_map(|o| o.case_key).collect();
        let mut failed: Vec<Option<EvalError>> = vec![None; cases.len()];
        match result {
            Ok(()) => {}
            Err(BatchError::Call(e)) => failed.iter_mut().for_each(|s| *s = Some(e.clone())),
            Err(BatchError::States { failed: states, .. }) => {
                for s in states {
                    failed[s.state] = Some(s.error);
                }
            }
        }
        for (k, (o, why)) in outputs.iter_mut().zip(failed).enumerate() {
            if let Some(e) = why {
                o.failed.push((f.name, keys.clone(), e));
                continue;
            }
            let rows: Vec<&[f64]> = f
                .outputs
                .iter()
                .zip(&out)
                .map(|(spec, v)| {
                    let len = spec.shape.len(n);
                    &v[k * len..(k + 1) * len]
                })
                .collect();
            push_values(&mut o.values, f, &rows, n);
        }
    }
    outputs
}

/// Evaluates all cases. Unlike [`evaluate_all_or_fail`], a function that fails leaves its
/// keys out of that case and is reported in the case's `failed` list.
pub fn evaluate_all(kd: &mut dyn Kinodynamics, cases: &[CaseInput]) -> Vec<CaseOutput> {
    cases.iter().map(|c| evaluate(kd, c)).collect()
}

/// Evaluates all cases, naming the first case and function that failed.
pub fn evaluate_all_or_fail(
    kd: &mut dyn Kinodynamics,
    cases: &[CaseInput],
) -> Result<Vec<CaseOutput>, CasesError> {
    let out = evaluate_all(kd, cases);
    for (case, o) in out.iter().enumerate() {
        if let Some((_, _, e)) = o.failed.first() {
            return Err(CasesError::Eval {
                case,
                source: e.clone(),
            });
        }
    }
    Ok(out)
}

/// What could not be computed, one line per function: its keys, in how many cases, and
/// the first error, with joint numbers turned into the chain's joint names.
pub fn failure_report(kd: &dyn Kinodynamics, outputs: &[CaseOutput]) -> Vec<String> {
    let mut lines: Vec<(&str, Vec<&str>, usize, usize, String)> = Vec::new();
    for (case, o) in outputs.iter().enumerate() {
        for (f, keys, e) in &o.failed {
            match lines.iter_mut().find(|l| l.0 == *f) {
                Some(l) => l.2 += 1,
                None => lines.push((f, keys.clone(), 1, case, describe(kd, e))),
            }
        }
    }
    lines
        .into_iter()
        .map(|(f, keys, count, first, why)| {
            format!(
                "not written: {} ({f}) in {count} of {} cases (first: case {first}): {why}",
                keys.join(", "),
                outputs.len()
            )
        })
        .collect()
}

/// An evaluation error in words, naming joints by name.
pub fn describe(kd: &dyn Kinodynamics, e: &EvalError) -> String {
    match e {
        EvalError::Massless {
            function,
            first_joint,
            dof,
        } => {
            let names: Vec<String> = (*first_joint..*dof)
                .map(|i| format!("'{}'", kd.joint_name(i)))
                .collect();
            format!(
                "{function}: the bodies moved by joints {} have no mass or inertia, so the mass matrix is singular (a kinematics-only URDF?)",
                names.join(", ")
            )
        }
        other => other.to_string(),
    }
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The output document: the header of the format (chain, joints, conventions) and, per
/// case, the inputs and every computed key.
pub fn to_json(
    robot: &str,
    urdf: &str,
    model: &ChainModel,
    cases: &[CaseInput],
    outputs: &[CaseOutput],
) -> Value {
    let mut doc = Map::new();
    doc.insert("robot".into(), json!(robot));
    doc.insert("urdf".into(), json!(urdf));
    doc.insert("base".into(), json!(model.base));
    doc.insert("tip".into(), json!(model.tip));
    doc.insert("joints".into(), json!(model.joint_names()));
    let g = model.params.gravity;
    doc.insert("gravity".into(), json!([g.x, g.y, g.z]));
    doc.insert(
        "generator".into(),
        json!({"library": format!("udq {}", env!("CARGO_PKG_VERSION"))}),
    );
    doc.insert(
        "joint_types".into(),
        json!(model
            .joints
            .iter()
            .map(|j| j.kind.as_str())
            .collect::<Vec<_>>()),
    );
    doc.insert(
        "joint_limits".into(),
        Value::Array(
            model
                .joints
                .iter()
                .map(|j| {
                    json!([
                        finite_or_null(j.limits.lower),
                        finite_or_null(j.limits.upper)
                    ])
                })
                .collect(),
        ),
    );
    doc.insert(
        "urdf_path".into(),
        Value::Array(
            model
                .urdf_path
                .iter()
                .map(|(n, t)| json!({"name": n, "type": t}))
                .collect(),
        ),
    );
    doc.insert(
        "bodies".into(),
        Value::Array(
            model
                .bodies
                .iter()
                .zip(&model.joints)
                .map(|(b, j)| {
                    json!({"joint": b.joint, "joint_type": j.kind.as_str(), "links": b.links,
                           "mass": b.mass, "com": b.com, "inertia_about_com": b.inertia_about_com})
                })
                .collect(),
        ),
    );
    doc.insert(
        "links_fixed_to_base".into(),
        json!(model.links_fixed_to_base),
    );
    let cases_json: Vec<Value> = cases
        .iter()
        .zip(outputs)
        .map(|(c, o)| {
            let mut case = Map::new();
            for k in [Input::Q, Input::Qd, Input::Qdd, Input::Tau] {
                // an input the evaluated functions do not read may be absent
                if !(c.get(k).is_empty() && model.dof() > 0) {
                    case.insert(k.case_key().into(), json!(c.get(k)));
                }
            }
            for (k, v) in &o.values {
                case.insert((*k).into(), v.clone());
            }
            Value::Object(case)
        })
        .collect();
    doc.insert("cases".into(), Value::Array(cases_json));
    Value::Object(doc)
}

/// Flattens a JSON number, array or nested array into its numbers.
pub fn flatten(v: &Value) -> Vec<f64> {
    match v {
        Value::Number(n) => vec![n.as_f64().unwrap_or(f64::NAN)],
        Value::Array(a) => a.iter().flat_map(flatten).collect(),
        _ => vec![f64::NAN],
    }
}

/// Whether `key` holds a pose as a unit dual quaternion (equal up to overall sign).
fn is_pose_key(key: &str) -> bool {
    FUNCTIONS
        .iter()
        .flat_map(|f| f.outputs)
        .any(|o| o.shape == Shape::Pose && o.case_key == Some(key))
}

/// The largest absolute difference per output key between two documents of the format
/// (`pose_udq` compared up to overall sign). Keys missing from `reference` are skipped.
pub fn compare(computed: &Value, reference: &Value) -> Vec<(&'static str, f64)> {
    let empty = vec![];
    let a = computed["cases"].as_array().unwrap_or(&empty);
    let b = reference["cases"].as_array().unwrap_or(&empty);
    output_keys()
        .iter()
        .filter(|k| b.first().is_some_and(|c| c.get(**k).is_some()))
        .map(|&k| {
            let mut worst: f64 = 0.0;
            for (ca, cb) in a.iter().zip(b) {
                let (va, vb) = (flatten(&ca[k]), flatten(&cb[k]));
                let diff = |sign: f64| {
                    if va.len() != vb.len() {
                        return f64::INFINITY;
                    }
                    va.iter()
                        .zip(&vb)
                        .map(|(x, y)| (sign * x - y).abs())
                        .fold(0.0, f64::max)
                };
                let d = if is_pose_key(k) {
                    diff(1.0).min(diff(-1.0))
                } else {
                    diff(1.0)
                };
                worst = worst.max(if d.is_nan() { f64::INFINITY } else { d });
            }
            if a.len() != b.len() {
                worst = f64::INFINITY;
            }
            (k, worst)
        })
        .collect()
}
