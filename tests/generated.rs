//! Generated code: against the generic path (1000 random states, every function, 1e-12
//! relative), against Pinocchio (1e-9), the registry, the op counts and the shape of the
//! emitted source.

mod common;

use udq::cases;
use udq::crosscheck::cross_check;
use udq::runtime::{EvalError, FunctionId, GenericChain, Kinodynamics, FUNCTIONS};

#[test]
fn every_generated_robot_matches_the_generic_path() {
    assert!(!udq::generated::ROBOTS.is_empty());
    for info in udq::generated::ROBOTS {
        let mut generated = (info.make)();
        assert_eq!(generated.backend(), udq::runtime::Backend::Generated);
        let mut generic = GenericChain::new(common::model(info.name));
        let r = cross_check(generated.as_mut(), &mut generic, 1000, 42).unwrap();
        assert_eq!(r.worst.len(), FUNCTIONS.len(), "every function is compared");
        for (f, d) in &r.worst {
            assert!(*d <= 1e-12, "{} {f}: {d:e}", info.name);
        }
    }
}

/// Generated code fuses its products wherever the CPU can: a native build compiles its
/// `mul_add`s to FMA instructions, and a build without FMA calls kernels compiled for
/// AVX2 + FMA where the CPU has them (`lanes::fma_kernels`). Either way it differs from
/// the unfused generic path by roundings (within 1e-12, above); only where it cannot fuse
/// is it the generic path bit for bit.
#[test]
fn generated_single_calls_fuse_where_the_cpu_can() {
    let fuses = cfg!(target_feature = "fma") || udq::runtime::lanes::fma_kernels();
    let info = udq::generated::info("baxter_right").unwrap();
    let mut generated = (info.make)();
    let mut generic = GenericChain::new(common::model("baxter_right"));
    let r = cross_check(generated.as_mut(), &mut generic, 50, 7).unwrap();
    for f in ["rnea", "aba", "rnea_derivatives", "kinematics"] {
        let d = r.worst.iter().find(|(k, _)| *k == f).unwrap().1;
        assert_eq!(
            d > 0.0,
            fuses,
            "{f}: worst relative difference {d:e}, fuses = {fuses}"
        );
    }
}

#[test]
fn the_cross_check_sees_a_one_part_per_billion_change() {
    let info = udq::generated::info("ur5").unwrap();
    let mut generated = (info.make)();
    let mut model = common::model("ur5");
    model.params.joints[2].inertia.mass *= 1.0 + 1e-9;
    let mut generic = GenericChain::new(model);
    let r = cross_check(generated.as_mut(), &mut generic, 20, 1).unwrap();
    let mut unchanged = GenericChain::new(common::model("ur5"));
    let base = cross_check(generated.as_mut(), &mut unchanged, 20, 1).unwrap();
    let get =
        |r: &udq::crosscheck::CrossCheck, f: &str| r.worst.iter().find(|(k, _)| *k == f).unwrap().1;
    assert!(get(&r, "rnea") > 1e-11, "{r:?}");
    assert!(get(&base, "rnea") < 1e-13, "{base:?}");
    // kinematics do not depend on masses: the same differences as against the unchanged
    // model (roundings where the generated code fuses, none where it does not)
    assert_eq!(get(&r, "fk"), get(&base, "fk"), "{r:?}");
    // and a chain with other joints is refused
    let mut left = GenericChain::new(common::model("baxter_left"));
    let mut right = udq::generated::robot("baxter_right").unwrap();
    assert!(cross_check(right.as_mut(), &mut left, 1, 1)
        .unwrap_err()
        .to_string()
        .contains("right_s0"));
}

#[test]
fn generated_code_matches_pinocchio() {
    for robot in ["baxter_right", "panda", "ur5"] {
        let mut kd = udq::generated::robot(robot).unwrap();
        let model = common::model(robot);
        let text = std::fs::read_to_string(common::repo().join(format!("tests/data/{robot}.json")))
            .unwrap();
        let (doc, inputs) = cases::parse_cases(&text, kd.dof()).unwrap();
        let outputs = cases::evaluate_all_or_fail(kd.as_mut(), &inputs).unwrap();
        let out = cases::to_json(robot, "x", &model, &inputs, &outputs);
        let diffs = cases::compare(&out, &doc);
        assert_eq!(diffs.len(), cases::output_keys().len());
        for (k, d) in diffs {
            assert!(d <= 1e-9, "{robot} {k}: {d:e}");
        }
    }
}

#[test]
fn registry_lists_the_manifest_and_refuses_strangers() {
    let names = udq::generated::names();
    let manifest: Vec<String> = common::manifest()
        .robots
        .iter()
        .map(|r| r.name.clone())
        .collect();
    assert_eq!(names, manifest);
    let e = udq::generated::robot("kuka_iiwa").err().unwrap();
    assert!(
        e.to_string()
            .contains("no generated code for robot 'kuka_iiwa'"),
        "{e}"
    );
    assert!(e.to_string().contains("baxter_right"));
    let info = udq::generated::info("baxter_right").unwrap();
    assert_eq!(info.dof, 7);
    assert_eq!(info.joint_names[0], "right_s0");
}

#[test]
fn wrong_lengths_and_non_finite_inputs_are_errors_not_panics() {
    let mut kd = udq::generated::robot("ur5").unwrap();
    let mut tau = [0.0; 6];
    let e = kd
        .rnea(&[0.0; 5], &[0.0; 6], &[0.0; 6], &mut tau)
        .unwrap_err();
    assert_eq!(e.to_string(), "q has length 5, expected 6");
    let e = kd
        .rnea(
            &[0.0; 6],
            &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
            &mut tau,
        )
        .unwrap_err();
    assert_eq!(e.to_string(), "qd[1] is not finite (NaN)");
    let mut short = [0.0; 5];
    assert!(kd.gravity(&[0.0; 6], &mut short).is_err());
    assert_eq!(kd.joint_name(99), "");
}

/// Through `eval`, both paths check every argument of every function of the table the
/// same way: the number of arrays, each length (named), finiteness.
#[test]
fn eval_checks_the_arguments_of_every_function_on_both_paths() {
    let mut generated = udq::generated::robot("ur5").unwrap();
    let (_, model) = udq::generated_robot("ur5").unwrap();
    let mut generic = GenericChain::new(model);
    let n = 6;
    let good = vec![0.1; n];
    for f in &FUNCTIONS {
        let inputs: Vec<&[f64]> = f.inputs.iter().map(|_| &good[..]).collect();
        for kd in [generated.as_mut() as &mut dyn Kinodynamics, &mut generic] {
            // every output entry is written
            let mut bufs: Vec<Vec<f64>> = f
                .outputs
                .iter()
                .map(|o| vec![f64::NAN; o.shape.len(n)])
                .collect();
            let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
            kd.eval(f.id, &inputs, &mut outs).unwrap();
            drop(outs);
            assert!(
                bufs.iter().flatten().all(|v| v.is_finite()),
                "{} {}",
                kd.backend(),
                f.name
            );
            // one input too few
            let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
            let e = kd.eval(f.id, &inputs[1..], &mut outs).unwrap_err();
            assert!(matches!(e, EvalError::Arity { .. }), "{}: {e}", f.name);
            assert!(e.to_string().starts_with(f.name), "{e}");
            // one output too many
            let mut extra = [0.0; 1];
            let mut more: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
            more.push(&mut extra);
            assert!(matches!(
                kd.eval(f.id, &inputs, &mut more).unwrap_err(),
                EvalError::Arity { .. }
            ));
            // the last output one entry short
            let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
            let last = outs.pop().unwrap();
            let len = last.len();
            outs.push(&mut last[..len - 1]);
            let e = kd.eval(f.id, &inputs, &mut outs).unwrap_err();
            let name = f.outputs.last().unwrap().name;
            assert_eq!(
                e,
                EvalError::Dimension {
                    arg: name,
                    expected: len,
                    got: len - 1
                },
                "{}",
                f.name
            );
            // a NaN in the last input
            let bad = [0.1, 0.1, f64::INFINITY, 0.1, 0.1, 0.1];
            let mut inputs_bad = inputs.clone();
            *inputs_bad.last_mut().unwrap() = &bad;
            let mut outs: Vec<&mut [f64]> = bufs.iter_mut().map(|v| &mut v[..]).collect();
            let e = kd.eval(f.id, &inputs_bad, &mut outs).unwrap_err();
            let arg = f.inputs.last().unwrap().name();
            assert_eq!(e.to_string(), format!("{arg}[2] is not finite (inf)"));
        }
    }
}

/// The typed methods are `eval` of their table entry.
#[test]
fn typed_methods_equal_eval() {
    let mut kd = udq::generated::robot("panda").unwrap();
    let n = kd.dof();
    let (q, qd, tau) = (vec![0.2; n], vec![-0.3; n], vec![1.5; n]);
    let mut qdd = vec![0.0; n];
    kd.aba(&q, &qd, &tau, &mut qdd).unwrap();
    let mut out = vec![0.0; n];
    kd.eval(FunctionId::Aba, &[&q, &qd, &tau], &mut [&mut out])
        .unwrap();
    assert_eq!(qdd, out);
    let x = kd.fk(&q).unwrap().to_array();
    let mut y = [0.0; 8];
    kd.eval(FunctionId::Fk, &[&q], &mut [&mut y]).unwrap();
    assert_eq!(x, y);
    assert_eq!(FunctionId::Kinematics.spec().name, "kinematics");
    assert_eq!(
        udq::runtime::functions::find("rnea").unwrap().id,
        FunctionId::Rnea
    );
}

#[test]
fn op_counts_are_published_and_fusion_shares_work() {
    for info in udq::generated::ROBOTS {
        let get = |f: &str| info.op_counts.iter().find(|(k, _)| *k == f).unwrap().1;
        let (kin, jac, jdqd, fk) = (
            get("kinematics"),
            get("jacobian"),
            get("jdot_qd"),
            get("fk"),
        );
        // one division per joint: the pivots of M's L D L^T factors
        assert!(
            kin.total() > 0 && get("aba").divs == info.dof,
            "{}",
            info.name
        );
        // the fused call costs less than its parts called one by one
        assert!(
            kin.total() < fk.total() + jac.total() + jdqd.total(),
            "{}: {kin:?}",
            info.name
        );
        // gravity is RNEA with qd = qdd = 0 folded away
        assert!(
            get("gravity").total() < get("rnea").total() / 2,
            "{}",
            info.name
        );
    }
}

#[test]
fn emitted_source_is_straight_line_and_readable() {
    let model = common::model("ur5");
    let text = std::fs::read_to_string(common::repo().join("robots/ur5.urdf")).unwrap();
    let spec = udq::codegen::RobotSpec {
        name: "ur5".into(),
        urdf_display: "robots/ur5.urdf".into(),
        urdf_text: text.clone(),
        snap_angles: None,
    };
    let g = udq::codegen::generate_module(&spec, &model).unwrap();
    let header: Vec<&str> = g.code.lines().take_while(|l| l.starts_with("//")).collect();
    assert!(header[0].contains("@generated by udq-codegen"));
    assert!(header
        .iter()
        .any(|l| l.contains(&udq::codegen::sha256_hex(&text))));
    assert!(header
        .iter()
        .any(|l| l.contains("shoulder_pan_joint (revolute)")));
    assert!(header
        .iter()
        .any(|l| l.trim_start_matches("//").trim_start().starts_with("rnea")));
    // the function bodies: no loops, no allocation, no panics, no indexing; the calls out
    // are the epilogues of the two derivatives (functions::Epilogue), at their ends: the
    // passes tip to base of both, then aba_derivatives' two dense products
    // (compared without whitespace: prettyplease breaks a long call over lines, with a
    // trailing comma in its generic arguments)
    let squash = |s: &str| s.split_whitespace().collect::<String>().replace(",>", ">");
    let code = squash(&g.code);
    let body = |name: &str| {
        let f = &g.code[g.code.find(&format!("pub fn {name}<")).unwrap()..];
        squash(&f[..f.find("\n}\n").unwrap()])
    };
    let (rnead, abad) = (body("rnea_derivatives"), body("aba_derivatives"));
    assert_eq!(code.matches("neg_product_n::<S,6>").count(), 2);
    assert_eq!(code.matches("derivative_sweep_n::<S,6>").count(), 2);
    assert_eq!(abad.matches("neg_product_n::<S,6>").count(), 2);
    assert_eq!(abad.matches("derivative_sweep_n::<S,6>").count(), 1);
    let sweep = abad.find("derivative_sweep_n::<S,6>(terms,&mutterm0,&mutterm1);");
    assert!(sweep.is_some_and(|k| k < abad.find("neg_product_n").unwrap()));
    assert!(abad.ends_with("neg_product_n::<S,6>(&*minv,&term1,dqdd_dqd);"));
    assert!(rnead.ends_with("derivative_sweep_n::<S,6>(terms,dtau_dq,dtau_dqd);"));
    // the traced parts are straight-line code alone; the public functions call them.
    // `terms` starts uninitialised and is taken as initialised after the traced part
    // (unsafe): sound only if that writes each of its 50 n entries, checked here
    for name in ["rnea_derivatives", "aba_derivatives"] {
        let traced = &g.code[g.code.find(&format!("fn {name}_traced<")).unwrap()..];
        let traced = &traced[..traced.find("\n}\n").unwrap()];
        assert!(!traced.contains("neg_product") && !traced.contains("derivative_sweep"));
        assert!(body(name).contains(&format!("{name}_traced::<S>(")));
        assert!(body(name).contains("letmutterms=[core::mem::MaybeUninit::<S>::uninit();300];"));
        assert!(traced.contains("terms: &mut [core::mem::MaybeUninit<S>; 300]"));
        let mut written = vec![0; 300];
        for line in traced.lines().map(str::trim) {
            if let Some(rest) = line.strip_prefix("terms[") {
                let (k, rest) = rest.split_once(']').unwrap();
                assert!(
                    rest.starts_with(" = core::mem::MaybeUninit::new("),
                    "{line}"
                );
                written[k.parse::<usize>().unwrap()] += 1;
            }
        }
        assert!(written.iter().all(|&w| w == 1), "{name}: {written:?}");
        assert_eq!(squash(traced).matches("terms").count(), 301, "{name}");
    }
    // one lane kernel per function and instruction set, each compiled for its features,
    // and `eval` and the sweep's out-of-line copy too
    for (module, features) in [("lanes_avx2", "avx2,fma"), ("lanes_avx512", "avx512f,fma")] {
        let m = &g.code[g.code.find(&format!("mod {module} {{")).unwrap()..];
        let attr = format!("#[target_feature(enable = \"{features}\")]");
        assert_eq!(
            m.matches(&attr).count(),
            udq::runtime::FUNCTIONS.len() + 2,
            "{module}"
        );
        assert!(
            m.contains("fn derivative_sweep_n<const N: usize>"),
            "{module}"
        );
        for f in &udq::runtime::FUNCTIONS {
            assert!(
                m.contains(&format!("fn {}(inputs: &[&[f64]]", f.name)),
                "{module} {}",
                f.name
            );
            assert!(
                m.contains(&format!("{}_traced::<V>(", f.name)),
                "{module} {}",
                f.name
            );
        }
    }
    let bodies: String = g.code
        [g.code.find("pub fn fk<").unwrap()..g.code.find("pub struct Robot").unwrap()]
        .lines()
        .filter(|l| !l.trim_start().starts_with("///") && !l.trim_start().starts_with("#["))
        .collect::<Vec<_>>()
        .join("\n");
    for bad in [
        "for ", "while ", "loop {", "Vec", "vec!", "unwrap", "expect(", "panic!", "Box",
    ] {
        assert!(!bodies.contains(bad), "generated functions contain {bad:?}");
    }
    let indexing = regex_like_indexing(&bodies);
    assert!(
        indexing.is_none(),
        "indexing in generated code: {indexing:?}"
    );
    // readable: pretty-printed, one statement a line, the locals declared in groups
    // (one `let (..);` per 128 of them: few nested scopes for a debug build's DWARF
    // writer) and those declarations packed into lines
    assert!(bodies.lines().all(|l| l.len() < 120));
    let traced = &g.code[g.code.find("fn rnea_derivatives_traced<").unwrap()..];
    let traced = &traced[..traced.find("\n}\n").unwrap()];
    let lets = traced.matches("\n    let ").count();
    let assigned = traced.lines().filter(|l| l.starts_with("    t")).count();
    assert!(assigned > 1000, "{assigned}");
    // (the inputs' destructuring and the half angles are one `let` each)
    assert!(
        lets <= 16 + assigned / 128,
        "{lets} lets for {assigned} locals"
    );
    let lines: Vec<&str> = traced.lines().collect();
    for w in lines.windows(2) {
        if w[0].trim() == "let (" {
            assert!(
                w[1].contains(", t"),
                "a declaration one local a line: {w:?}"
            );
        }
    }
    assert!(g.code.contains("let [q0, q1, q2, q3, q4, q5] = *q;"));
}

/// The first index expression in `s` (`ident[..]` or `)[..]`; types like `[S; 6]` do
/// not count) other than a statement writing one entry of an output array at a literal
/// index (`jacobian[11] = t17;`, bounds-checked when compiled: an index out of a fixed
/// array's range is a compile error).
fn regex_like_indexing(s: &str) -> Option<String> {
    let b = s.as_bytes();
    for i in 1..b.len() {
        if b[i] == b'['
            && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b')')
            && !is_output_entry_write(s, i)
        {
            return Some(s[i.saturating_sub(20)..(i + 10).min(s.len())].to_string());
        }
    }
    None
}

/// Whether the `[` at `at` opens `NAME[DIGITS] = ` at the start of a line, `NAME` an
/// output of the function table or the derivatives' `terms`.
fn is_output_entry_write(s: &str, at: usize) -> bool {
    let line_start = s[..at].rfind('\n').map_or(0, |k| k + 1);
    let name = s[line_start..at].trim_start();
    let is_output = name == "terms"
        || udq::runtime::FUNCTIONS
            .iter()
            .any(|f| f.outputs.iter().any(|o| o.name == name));
    let rest = &s[at + 1..];
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    is_output && digits > 0 && rest[digits..].starts_with("] = ")
}

#[test]
fn every_module_carries_the_chain_model_it_was_generated_from() {
    // MODEL, turned back into a ChainModel, is the URDF reader's model exactly: names,
    // limits, bodies, and every f64 of the chain parameters
    for info in udq::generated::ROBOTS {
        let from_code = (info.model)();
        let from_urdf = common::model(info.name);
        assert!(
            from_code == from_urdf,
            "{}: the constant model differs",
            info.name
        );
        // and the module names its URDF relative to the manifest, not by an absolute path
        assert!(
            !info.urdf.starts_with('/') && !info.urdf.contains(':'),
            "{}",
            info.urdf
        );
        assert_eq!(info.urdf_sha256.len(), 64);
    }
}

/// One trait, one behaviour: past the last joint both paths give `""`, `Revolute` and no
/// limits (the generated code always did; the generic path panicked).
#[test]
fn joint_metadata_past_the_last_joint_is_the_same_on_both_paths() {
    for (name, model) in common::manifest_models() {
        let generated = udq::generated::robot(&name).unwrap();
        let generic = udq::runtime::GenericChain::new(model);
        let n = generic.dof();
        for kd in [&*generated as &dyn Kinodynamics, &generic] {
            for i in [n, n + 1, usize::MAX] {
                assert_eq!(kd.joint_name(i), "", "{name} {}", kd.backend());
                assert_eq!(kd.joint_kind(i), udq::runtime::JointKind::Revolute);
                assert_eq!(kd.joint_limits(i), udq::runtime::model::JointLimits::NONE);
            }
            assert_eq!(kd.joint_name(n - 1), generic.joint_name(n - 1));
        }
    }
}
