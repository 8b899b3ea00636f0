//! Writes the synthetic chains' URDFs (seeded, so every build writes the same ones) and
//! generates their modules, recording how long generation took and how big each module is.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

pub const SIZES: [usize; 4] = [6, 12, 24, 48];

/// xorshift64*, seeded: the chains are random but fixed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A serial chain of `n` revolute joints: random unit axes, offsets of 5-15 cm with random
/// rpy, and random positive-definite inertias.
pub fn synthetic_chain(n: usize, seed: u64) -> String {
    let mut r = Rng(seed);
    let mut s = format!("<robot name=\"chain{n}\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        let (m, a, b, c) = (
            r.range(0.2, 3.0),
            r.range(1e-3, 2e-2),
            r.range(1e-3, 2e-2),
            r.range(1e-3, 2e-2),
        );
        let (ixy, ixz, iyz) = (
            r.range(-0.1, 0.1) * a,
            r.range(-0.1, 0.1) * b,
            r.range(-0.1, 0.1) * c,
        );
        let com = [
            r.range(-0.05, 0.05),
            r.range(-0.05, 0.05),
            r.range(0.0, 0.1),
        ];
        let _ = writeln!(
            s,
            "<link name=\"l{i}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><mass value=\"{m}\"/><inertia ixx=\"{a}\" ixy=\"{ixy}\" ixz=\"{ixz}\" iyy=\"{b}\" iyz=\"{iyz}\" izz=\"{c}\"/></inertial></link>",
            com[0], com[1], com[2], r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)
        );
        let mut ax = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
        let norm = (ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]).sqrt();
        ax = ax.map(|v| v / norm);
        let _ = writeln!(
            s,
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{p}\"/><child link=\"l{i}\"/><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/></joint>",
            r.range(-0.05, 0.05), r.range(-0.05, 0.05), r.range(0.05, 0.15),
            r.range(-1.5, 1.5), r.range(-1.5, 1.5), r.range(-1.5, 1.5),
            ax[0], ax[1], ax[2],
            p = i - 1
        );
    }
    s.push_str("</robot>\n");
    s
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    let mut stats = String::from("/// `(name, joints, generation seconds, module bytes, module lines)`.\npub const STATS: &[(&str, usize, f64, usize, usize)] = &[\n");
    let mut registry = String::new();
    let mut tsv = String::from("name\tjoints\tgeneration_s\tmodule_bytes\tmodule_lines\n");
    for n in SIZES {
        let name = format!("chain{n}");
        let urdf = out.join(format!("{name}.urdf"));
        std::fs::write(&urdf, synthetic_chain(n, 0x5CA1E + n as u64))?;
        let t = Instant::now();
        let c = udq_codegen::configure()
            .robot(&name, &urdf, "l0", format!("l{n}"))
            .compile()?;
        let secs = t.elapsed().as_secs_f64();
        let code = &c[0].code;
        let _ = writeln!(
            stats,
            "    (\"{name}\", {n}, {secs:.3}, {}, {}),",
            code.len(),
            code.lines().count()
        );
        let _ = writeln!(
            tsv,
            "{name}\t{n}\t{secs:.3}\t{}\t{}",
            code.len(),
            code.lines().count()
        );
        let _ = writeln!(registry, "#[allow(clippy::all, dead_code)]\npub mod {name} {{ include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\")); }}");
    }
    stats.push_str("];\n");
    std::fs::write(out.join("stats.rs"), stats)?;
    std::fs::write(out.join("chains.rs"), registry)?;
    std::fs::write(out.join("stats.tsv"), tsv)?;
    println!("cargo:rerun-if-changed=build.rs");
    Ok(())
}
