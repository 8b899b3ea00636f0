//! `udq robots`: the robots with generated code, and the batch lanes of this CPU.

use anyhow::Result;
pub(crate) fn run_robots() -> Result<()> {
    let robots = udq::generated::ROBOTS;
    if robots.is_empty() {
        println!("no generated robots (the manifest the build read lists none)");
    }
    for r in robots {
        println!(
            "{:<14} {} joints  {} -> {}  ({})",
            r.name, r.dof, r.base, r.tip, r.urdf
        );
        // operations per call of every generated function, in table order
        let ops: Vec<String> = r
            .op_counts
            .iter()
            .map(|(f, c)| format!("{f} {}", c.total()))
            .collect();
        for line in ops.chunks(5) {
            println!("    ops: {}", line.join(", "));
        }
    }
    // what the batch path runs on here (the lane kernels are chosen at run time)
    use udq::runtime::lanes::Isa;
    let isa = Isa::current();
    let compiled: Vec<&str> = [Isa::Avx512, Isa::Avx2]
        .iter()
        .filter(|_| cfg!(target_arch = "x86_64"))
        .map(|i| i.name())
        .collect();
    println!(
        "batch lanes: {} on this CPU (lane kernels in this build: {}; UDQ_ISA=avx512|avx2|scalar picks a narrower one)",
        isa.name(),
        if compiled.is_empty() { "none, scalar only".to_string() } else { compiled.join(", ") }
    );
    Ok(())
}
