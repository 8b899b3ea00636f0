fn main() -> Result<(), Box<dyn std::error::Error>> {
    udq_codegen::configure()
        .robot(
            "baxter_right",
            "../../robots/baxter.urdf",
            "base",
            "right_hand_link",
        )
        .compile()?;
    Ok(())
}
