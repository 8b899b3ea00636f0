//! `udq eval` and `udq verify`: the functions of the table at the cases of a JSON file.

use super::{file_name, parse_backend, parse_vec3};
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use udq::cases;
use udq::runtime::batch::BatchOptions;
use udq::runtime::model::{chain_from_urdf_file, ModelError};
use udq::runtime::registry::RobotFn;
use udq::runtime::Backend;
use udq::runtime::{ChainModel, GenericChain, Kinodynamics};

#[derive(Args)]
pub(crate) struct EvalArgs {
    /// URDF file of the robot (generic path).
    #[arg(long, requires_all = ["base", "tip"], conflicts_with = "robot")]
    pub(crate) urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long)]
    pub(crate) base: Option<String>,
    /// Tip link of the chain.
    #[arg(long)]
    pub(crate) tip: Option<String>,
    /// A generated robot (see `udq robots`), instead of --urdf/--base/--tip.
    #[arg(long)]
    pub(crate) robot: Option<String>,
    /// With --robot: evaluate through the generated module or the generic path.
    #[arg(long, default_value = "generated", value_name = "generated|generic", value_parser = parse_backend)]
    pub(crate) dynamics: Backend,
    /// Cases file in the format of tests/data/README.md.
    #[arg(long)]
    pub(crate) cases: PathBuf,
    /// Write the output here instead of standard output.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Evaluate only these functions (comma-separated names of `udq robots`); the cases
    /// then need only the inputs they read [default: every function with a key in the
    /// format].
    #[arg(long, value_delimiter = ',')]
    pub(crate) functions: Vec<String>,
    /// Threads for the batch evaluation (0: every core).
    #[arg(long, default_value_t = 0)]
    pub(crate) threads: usize,
    /// Gravity in the base frame, m/s^2 [default: 0,0,-9.81, or what the robot was
    /// generated with]: a wall- or ceiling-mounted arm. On a generated robot only with
    /// `--dynamics generic` (generated code has its gravity built in: the builder's
    /// `.gravity(..)` or the manifest's `gravity`).
    #[arg(long, value_name = "GX,GY,GZ", allow_hyphen_values = true, value_parser = parse_vec3)]
    pub(crate) gravity: Option<[f64; 3]>,
}

/// The chain named on the command line: (robot name, URDF file name, model, evaluator).
pub(crate) type Chain = (String, String, ChainModel, Box<dyn Kinodynamics>);

pub(crate) fn load_chain(a: &EvalArgs) -> Result<Chain> {
    if let Some(urdf) = &a.urdf {
        let (base, tip) = (
            a.base.as_deref().unwrap_or(""),
            a.tip.as_deref().unwrap_or(""),
        );
        // a file that cannot be read is named by the error itself; any other gets the path
        let mut model = chain_from_urdf_file(urdf, base, tip).map_err(|e| match e {
            ModelError::Io { .. } => anyhow::Error::new(e),
            e => anyhow::Error::new(e).context(urdf.display().to_string()),
        })?;
        if let Some(g) = a.gravity {
            model = model.with_gravity(g)?;
        }
        let file = file_name(urdf);
        let name = Path::new(&file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let kd = Box::new(GenericChain::new(model.clone()));
        return Ok((name, file, model, kd));
    }
    let Some(robot) = &a.robot else {
        bail!("name the chain with --urdf FILE --base LINK --tip LINK, or --robot NAME");
    };
    let (info, mut model) = udq::generated_robot(robot)?;
    if let Some(g) = a.gravity.filter(|&g| g != model.gravity()) {
        if a.dynamics == Backend::Generated {
            return Err(anyhow!(
                "--gravity {g:?}: robot '{robot}' was generated with gravity {:?}, built into its code; use --dynamics generic, or generate it with that gravity (the builder's .gravity(..), the manifest's gravity)",
                model.gravity()
            ));
        }
        model = model.with_gravity(g)?;
    }
    let kd: Box<dyn Kinodynamics> = match a.dynamics {
        Backend::Generated => (info.make)(),
        Backend::Generic => Box::new(GenericChain::new(model.clone())),
    };
    Ok((robot.clone(), file_name(Path::new(info.urdf)), model, kd))
}

/// The functions `--functions` names (every function of the format without it).
pub(crate) fn eval_functions(names: &[String]) -> Result<Vec<&'static udq::runtime::Function>> {
    let all = cases::format_functions();
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|name| {
            all.iter().copied().find(|f| f.name == name).ok_or_else(|| {
                let known: Vec<&str> = all.iter().map(|f| f.name).collect();
                anyhow!(
                    "--functions: no function '{name}' (functions: {})",
                    known.join(", ")
                )
            })
        })
        .collect()
}

/// `cases::evaluate_batch` on a generated robot, with its own type.
pub(crate) struct EvalCases<'a> {
    pub(crate) cases: &'a [cases::CaseInput],
    pub(crate) functions: &'a [&'static udq::runtime::Function],
    pub(crate) opts: BatchOptions,
}

impl RobotFn for EvalCases<'_> {
    type Output = Vec<cases::CaseOutput>;
    fn call<K: Kinodynamics + Clone + Send + 'static>(self, mut robot: K) -> Self::Output {
        cases::evaluate_batch(&mut robot, self.cases, self.functions, &self.opts)
    }
}

pub(crate) fn run_eval(a: &EvalArgs, verify: bool) -> Result<()> {
    let started = std::time::Instant::now();
    let (name, file, model, kd) = load_chain(a)?;
    let functions = eval_functions(&a.functions)?;
    let text = std::fs::read_to_string(&a.cases)
        .with_context(|| format!("cannot read cases file {}", a.cases.display()))?;
    let (doc, inputs) = cases::parse_cases_for(&text, model.dof(), &cases::inputs_of(&functions))
        .with_context(|| format!("{}", a.cases.display()))?;
    let robot = doc["robot"].as_str().map(str::to_owned).unwrap_or(name);
    // a cases file that states its gravity (the reference files do) was made for it
    if let Some(g) = doc["gravity"].as_array() {
        let g: Vec<f64> = g.iter().filter_map(|v| v.as_f64()).collect();
        if g[..] != model.gravity()[..] {
            let msg = format!(
                "{} states gravity {g:?}, the chain has {:?} (--gravity sets it)",
                a.cases.display(),
                model.gravity()
            );
            if verify {
                bail!(msg);
            }
            eprintln!("udq eval: warning: {msg}");
        }
    }
    let opts = BatchOptions::threads(a.threads);
    let outputs = match (&a.robot, kd.backend()) {
        (Some(r), Backend::Generated) => udq::generated::with_robot(
            r,
            EvalCases {
                cases: &inputs,
                functions: &functions,
                opts,
            },
        )?,
        _ => cases::evaluate_batch(
            &mut GenericChain::new(model.clone()),
            &inputs,
            &functions,
            &opts,
        ),
    };
    eprintln!(
        "udq eval: {} function(s) x {} case(s) of {robot} ({} path, {} joints, {}) in {:.0} ms",
        functions.len(),
        inputs.len(),
        kd.backend(),
        model.dof(),
        if kd.backend() == Backend::Generated {
            udq::runtime::lanes::Isa::current().name()
        } else {
            "scalar"
        },
        started.elapsed().as_secs_f64() * 1e3
    );
    let failures = cases::failure_report(kd.as_ref(), &outputs);
    for f in &failures {
        eprintln!("udq eval: {f}");
    }
    let out = cases::to_json(&robot, &file, &model, &inputs, &outputs);
    if verify {
        let diffs = cases::compare(&out, &doc);
        if diffs.is_empty() {
            return Err(anyhow!(
                "{} holds no reference values to compare with",
                a.cases.display()
            ));
        }
        println!(
            "{robot}: {} cases, {} joints, {} path; max |udq - reference| per key:",
            inputs.len(),
            model.dof(),
            kd.backend()
        );
        let mut worst: f64 = 0.0;
        for (k, d) in &diffs {
            println!("  {k:<15} {d:.3e}");
            worst = worst.max(*d);
        }
        let tol = 1e-9;
        if worst > tol {
            return Err(anyhow!("largest difference {worst:.3e} exceeds {tol:e}"));
        }
        println!("all within {tol:e}");
        return failures_to_result(&failures);
    }
    let s = serde_json::to_string_pretty(&out).context("the output as JSON")?;
    match &a.out {
        Some(p) => {
            std::fs::write(p, s + "\n").with_context(|| format!("cannot write {}", p.display()))?
        }
        None => println!("{s}"),
    }
    failures_to_result(&failures)
}

/// Every key that could be computed is written, each function that could not be has been
/// reported on stderr, and then the exit status is non-zero.
pub(crate) fn failures_to_result(failures: &[String]) -> Result<()> {
    if failures.is_empty() {
        return Ok(());
    }
    Err(anyhow!(
        "{} function(s) could not be evaluated; every other key was written",
        failures.len()
    ))
}
