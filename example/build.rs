fn main() -> Result<(), Box<dyn std::error::Error>> {
    udq_codegen::configure()
        .robot("six_r", "urdf/six_r.urdf", "base_link", "tool0")
        .compile()?;
    Ok(())
}
