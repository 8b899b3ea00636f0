fn main() -> Result<(), Box<dyn std::error::Error>> {
    udq_codegen::configure()
        .robot("ur5", "../robots/ur5.urdf", "base_link", "tool0")
        .compile()?;
    Ok(())
}
