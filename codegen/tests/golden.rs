//! The generator's output pinned: `tests/data/two_link.urdf` must generate exactly
//! `tests/data/two_link.rs` (run with `UPDATE_EXPECT=1` to accept a deliberate change,
//! and review the diff). The expected module is also compiled into this test and evaluated,
//! so it is known to be valid code that agrees with the generic path. And the output does
//! not depend on where the inputs live: two copies in two directories give the same bytes.

use std::path::{Path, PathBuf};
use udq_runtime::{GenericChain, Kinodynamics};

#[allow(clippy::all, dead_code)]
mod two_link {
    include!("data/two_link.rs");
}

#[allow(clippy::all, dead_code)]
mod two_link_tilted {
    include!("data/two_link_tilted.rs");
}

#[allow(clippy::all, dead_code)]
mod massless_arm {
    include!("data/massless_arm.rs");
}

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn generate_robot(dir: &Path, name: &str) -> String {
    let g = udq_codegen::configure()
        .base_dir(dir)
        .robot(name, format!("{name}.urdf"), "base", "tool")
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap();
    g[0].code.clone()
}

#[test]
fn the_small_arm_generates_the_expected_module() {
    compare_with_golden("two_link");
}

/// The small arm on a tilted base: gravity with every component nonzero.
const TILTED: [f64; 3] = [2.5, -4.0, -8.5];

#[test]
fn the_small_arm_under_another_gravity_generates_the_expected_module() {
    let g = udq_codegen::configure()
        .base_dir(data())
        .robot("two_link_tilted", "two_link.urdf", "base", "tool")
        .gravity(TILTED)
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap();
    check_golden("two_link_tilted", &g[0].code);
}

#[test]
fn the_kinematics_only_arm_generates_the_expected_module() {
    compare_with_golden("massless_arm");
}

fn compare_with_golden(name: &str) {
    check_golden(name, &generate_robot(&data(), name));
}

fn check_golden(name: &str, code: &str) {
    every_unsafe_block_says_why(name, code);
    // relative to this file; UPDATE_EXPECT=1 writes it (expect-test), with a diff
    // printed when they differ
    expect_test::expect_file![format!("data/{name}.rs")].assert_eq(code);
}

/// Every `unsafe` block of a generated module has its `// SAFETY:` comment on the line
/// above, and there is at least one (the module has lane kernels and derivatives).
fn every_unsafe_block_says_why(name: &str, code: &str) {
    let lines: Vec<&str> = code.lines().collect();
    let mut blocks = 0;
    for (i, line) in lines.iter().enumerate() {
        if line.contains("unsafe {") && !line.trim_start().starts_with("//") {
            blocks += 1;
            let above = if i > 0 { lines[i - 1].trim_start() } else { "" };
            assert!(
                above.starts_with("// SAFETY: "),
                "{name}, line {}: `{}` without a SAFETY comment above it",
                i + 1,
                line.trim()
            );
        }
    }
    assert!(
        blocks > 0,
        "{name}: no unsafe block found (the check would be vacuous)"
    );
}

#[test]
fn the_expected_module_agrees_with_the_generic_path() {
    let model =
        udq_runtime::model::chain_from_urdf_file(data().join("two_link.urdf"), "base", "tool")
            .unwrap();
    assert!(udq_runtime::ChainModel::from_const(&two_link::MODEL) == model);
    let mut generic = GenericChain::new(model);
    let mut gen = two_link::Robot;
    for (q, qd, qdd) in [
        ([0.3, 0.1], [0.5, -0.2], [1.0, 0.4]),
        ([-1.2, 0.25], [-0.7, 0.3], [-0.2, 2.0]),
    ] {
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        gen.rnea(&q, &qd, &qdd, &mut a).unwrap();
        generic.rnea(&q, &qd, &qdd, &mut b).unwrap();
        for k in 0..2 {
            assert!(
                (a[k] - b[k]).abs() <= 1e-12 * (1.0 + b[k].abs()),
                "{a:?} {b:?}"
            );
        }
        let (x, y) = (gen.fk(&q).unwrap(), generic.fk(&q).unwrap());
        for (u, v) in x.to_array().iter().zip(y.to_array()) {
            assert!((u - v).abs() <= 1e-14);
        }
    }
}

/// Generated under a gravity of the builder's, every function equals the generic path on
/// the same chain under that gravity (the dynamics differ from the default gravity's).
#[test]
fn generated_code_under_another_gravity_agrees_with_the_generic_path() {
    use udq_runtime::FUNCTIONS;
    let model =
        udq_runtime::model::chain_from_urdf_file(data().join("two_link.urdf"), "base", "tool")
            .unwrap();
    let tilted = model.clone().with_gravity(TILTED).unwrap();
    assert_eq!(two_link_tilted::GRAVITY, TILTED);
    assert_eq!(two_link::GRAVITY, udq_runtime::model::GRAVITY);
    assert!(udq_runtime::ChainModel::from_const(&two_link_tilted::MODEL) == tilted);
    let mut generic = GenericChain::new(tilted);
    let mut upright = GenericChain::new(model);
    let mut gen = two_link_tilted::Robot;
    let state = [[0.3, 0.1], [0.5, -0.2], [1.0, 0.4]];
    for f in &FUNCTIONS {
        let inputs: Vec<&[f64]> = (0..f.inputs.len()).map(|k| &state[k][..]).collect();
        let mut a = f.output_buffers(2);
        let mut b = f.output_buffers(2);
        let mut c = f.output_buffers(2);
        {
            let mut ra: Vec<&mut [f64]> = a.iter_mut().map(|v| &mut v[..]).collect();
            gen.eval(f.id, &inputs, &mut ra).unwrap();
            let mut rb: Vec<&mut [f64]> = b.iter_mut().map(|v| &mut v[..]).collect();
            generic.eval(f.id, &inputs, &mut rb).unwrap();
            let mut rc: Vec<&mut [f64]> = c.iter_mut().map(|v| &mut v[..]).collect();
            upright.eval(f.id, &inputs, &mut rc).unwrap();
        }
        for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                "{}: {x} vs {y}",
                f.name
            );
        }
        // the dynamics see the gravity; the kinematics do not
        let moved = b
            .iter()
            .flatten()
            .zip(c.iter().flatten())
            .any(|(x, y)| (x - y).abs() > 1e-3);
        let dynamics = !f.name.starts_with("jacobian")
            && !matches!(
                f.name,
                "fk" | "jdot_qd" | "kinematics" | "mass_matrix" | "mass_matrix_inverse"
            );
        assert_eq!(moved, dynamics, "{}", f.name);
    }
}

#[test]
fn two_checkouts_in_two_places_give_identical_bytes() {
    let root = std::env::temp_dir().join(format!("udq-golden-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let manifest = "[[robot]]\nname = \"two_link\"\nurdf = \"urdf/two_link.urdf\"\nbase = \"base\"\ntip = \"tool\"\n";
    let mut outputs = Vec::new();
    for place in ["a", "somewhere/much/deeper/b"] {
        let dir = root.join(place);
        std::fs::create_dir_all(dir.join("urdf")).unwrap();
        std::fs::create_dir_all(dir.join("out")).unwrap();
        std::fs::copy(data().join("two_link.urdf"), dir.join("urdf/two_link.urdf")).unwrap();
        std::fs::write(dir.join("robots.toml"), manifest).unwrap();
        udq_codegen::configure()
            .base_dir(&dir)
            .manifest("robots.toml")
            .out_dir(dir.join("out"))
            .registry(true)
            .emit_rerun_if_changed(false)
            .compile()
            .unwrap();
        let module = std::fs::read(dir.join("out/two_link.rs")).unwrap();
        let registry = std::fs::read(dir.join("out/registry.rs")).unwrap();
        assert!(!String::from_utf8_lossy(&module).contains(root.to_str().unwrap()));
        outputs.push((module, registry));
    }
    assert!(outputs[0] == outputs[1], "the two builds differ");
    // the header names the URDF as the manifest does
    assert!(String::from_utf8_lossy(&outputs[0].0).contains("// urdf:  urdf/two_link.urdf\n"));
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn builder_errors_name_the_robot_and_the_problem() {
    let e = udq_codegen::configure()
        .base_dir(data())
        .robot("Two-Link", "two_link.urdf", "base", "tool")
        .generate()
        .unwrap_err();
    assert!(
        e.to_string().contains("Two-Link") && e.to_string().contains("identifier"),
        "{e}"
    );
    let e = udq_codegen::configure()
        .base_dir(data())
        .robot("two_link", "missing.urdf", "base", "tool")
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err();
    assert!(matches!(e, udq_codegen::BuildError::ReadUrdf { .. }), "{e}");
    assert!(e.to_string().contains("missing.urdf"), "{e}");
    let e = udq_codegen::configure()
        .base_dir(data())
        .robot("two_link", "two_link.urdf", "base", "nowhere")
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err();
    assert!(matches!(e, udq_codegen::BuildError::Model { .. }), "{e}");
    assert!(e.to_string().contains("nowhere"), "{e}");
    // what a build script's `fn main() -> Result<(), Box<dyn Error>>` prints on `?`: the
    // message on one line, not the variant's fields
    let message = e.to_string();
    let boxed: Box<dyn std::error::Error> = Box::new(e);
    let printed = format!("Error: {boxed:?}");
    assert_eq!(printed, format!("Error: {message}"));
    assert!(
        printed.starts_with("Error: robot 'two_link' ("),
        "{printed}"
    );
    assert!(
        printed.contains("two_link.urdf): the tip link 'nowhere' is not defined in the URDF ("),
        "{printed}"
    );
    assert!(
        !printed.contains('\n') && !printed.contains('{'),
        "{printed}"
    );
    let e = udq_codegen::configure()
        .base_dir(data())
        .robot("two_link", "two_link.urdf", "base", "tool")
        .runtime_crate("not a path")
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err();
    assert!(matches!(e, udq_codegen::BuildError::Codegen { .. }), "{e}");
    let e = udq_codegen::configure()
        .robot("two_link", "two_link.urdf", "base", "tool")
        .robot("two_link", "two_link.urdf", "base", "tool")
        .base_dir(data())
        .emit_rerun_if_changed(false)
        .generate()
        .unwrap_err();
    assert!(e.to_string().contains("two robots have this name"), "{e}");
    let e = udq_codegen::configure()
        .robot("two_link", "two_link.urdf", "base", "tool")
        .base_dir(data())
        .snap_angles(f64::NAN)
        .generate()
        .unwrap_err();
    assert!(e.to_string().contains("snap_angles"), "{e}");
    let e = udq_codegen::configure()
        .robot("two_link", "two_link.urdf", "base", "tool")
        .base_dir(data())
        .gravity([0.0, f64::INFINITY, -9.81])
        .generate()
        .unwrap_err();
    assert!(
        e.to_string().contains("gravity") && e.to_string().contains("finite"),
        "{e}"
    );
}

/// A kinematics-only URDF (no `<inertial>` anywhere): the generator emits its kinematics,
/// equal to the generic path's; forward dynamics reports the massless bodies on both
/// paths, with the same typed error; the dynamics that need no inverse (RNEA, M, h, g)
/// are the zeros they are for a massless chain.
#[test]
fn a_kinematics_only_arm_has_kinematics_and_names_its_massless_bodies() {
    use udq_runtime::{EvalError, FunctionId};
    let model =
        udq_runtime::model::chain_from_urdf_file(data().join("massless_arm.urdf"), "base", "tool")
            .unwrap();
    assert_eq!(model.massless_from(), Some(0));
    assert_eq!(massless_arm::MASSLESS_FROM, Some(0));
    let mut generic = GenericChain::new(model);
    let mut gen = massless_arm::Robot;
    let (q, qd) = ([0.4, -0.7], [0.2, 0.5]);
    let (x, y) = (gen.fk(&q).unwrap(), generic.fk(&q).unwrap());
    for (u, v) in x.to_array().iter().zip(y.to_array()) {
        assert!((u - v).abs() <= 1e-14);
    }
    // the tip: the shoulder 0.3 m up, the elbow 0.4 m out, the tool 0.3 m beyond it
    let p = x.translation();
    let reach = 0.4 + 0.3 * (-0.7f64).cos();
    assert!((p.x - reach * 0.4f64.cos()).abs() < 1e-12, "{p:?}");
    assert!((p.z - (0.3 - 0.3 * (-0.7f64).sin())).abs() < 1e-12, "{p:?}");
    let (mut ja, mut jb) = ([0.0; 12], [0.0; 12]);
    gen.jacobian(&q, &mut ja).unwrap();
    generic.jacobian(&q, &mut jb).unwrap();
    assert!(ja.iter().zip(&jb).all(|(a, b)| (a - b).abs() <= 1e-14));
    let expected = EvalError::Massless {
        function: "aba",
        first_joint: 0,
        dof: 2,
    };
    let mut qdd = [0.0; 2];
    assert_eq!(
        gen.aba(&q, &qd, &[1.0, 1.0], &mut qdd).unwrap_err(),
        expected
    );
    assert_eq!(
        generic.aba(&q, &qd, &[1.0, 1.0], &mut qdd).unwrap_err(),
        expected
    );
    assert!(expected.to_string().contains("joints 0 to 1"), "{expected}");
    let mut tau = [1.0; 2];
    gen.rnea(&q, &qd, &[1.0, 2.0], &mut tau).unwrap();
    assert_eq!(tau, [0.0, 0.0]);
    let mut out = [f64::NAN; 4];
    generic
        .eval(FunctionId::MassMatrix, &[&q], &mut [&mut out])
        .unwrap();
    assert_eq!(out, [0.0; 4]);
}

/// One operation count: a snapped robot's counts "as written" (`OP_COUNTS_AS_WRITTEN`,
/// the header's "operations unsnapped" line, from `module::op_counts` without emitting)
/// equal the counts of the module generated from the same URDF without snapping (from
/// the emitter), for every function, `aba_derivatives` and its dense epilogue included.
#[test]
fn a_snapped_robot_counts_its_unsnapped_operations_as_the_emitter_does() {
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots");
    let generate = |snap: Option<f64>| {
        let mut b = udq_codegen::configure()
            .base_dir(&robots)
            .robot("ur5", "ur5.urdf", "base_link", "tool0")
            .emit_rerun_if_changed(false);
        if let Some(t) = snap {
            b = b.snap_angles(t);
        }
        b.generate().unwrap().remove(0)
    };
    let snapped = generate(Some(1e-6));
    let plain = generate(None);
    let line = snapped
        .code
        .lines()
        .find_map(|l| l.strip_prefix("// operations unsnapped: "))
        .expect("a snapped module says what snapping changed");
    let expected: Vec<String> = plain
        .op_counts
        .iter()
        .map(|(f, c)| format!("{f} {}", c.total()))
        .collect();
    assert_eq!(line, expected.join(", "));
    // snapping did remove operations (so the two counts are of different code)
    let total = |g: &udq_codegen::CompiledRobot| -> usize {
        g.op_counts.iter().map(|(_, c)| c.total()).sum()
    };
    assert!(total(&snapped) < total(&plain));
    // and the epilogue is in both: 2 n^3 adds and muls and 2 n^2 negs on top of the trace
    let aba_d = |g: &udq_codegen::CompiledRobot| {
        g.op_counts
            .iter()
            .find(|(f, _)| *f == "aba_derivatives")
            .unwrap()
            .1
    };
    assert!(aba_d(&plain).adds >= 2 * 6 * 6 * 6 && aba_d(&snapped).negs >= 2 * 6 * 6);
}

/// `fma_kernels(false)` leaves out the AVX2 + FMA copies and their dispatch, and nothing
/// else: the module is the default one minus those lines.
#[test]
fn fma_kernels_off_leaves_out_the_kernels_and_their_dispatch() {
    let make = |on: bool| {
        udq_codegen::configure()
            .base_dir(data())
            .robot("two_link", "two_link.urdf", "base", "tool")
            .emit_rerun_if_changed(false)
            .fma_kernels(on)
            .generate()
            .unwrap()
            .remove(0)
            .code
    };
    let (on, off) = (make(true), make(false));
    assert!(on.contains("mod scalar_fma") && on.contains("lanes::fma_kernels()"));
    assert!(!off.contains("scalar_fma") && !off.contains("fma_kernels"));
    assert!(off.contains("fn rnea_derivatives") && off.contains("mod lanes_avx2"));
    assert!(off.len() < on.len());
    syn::parse_file(&off).expect("the module without the kernels parses");
}
