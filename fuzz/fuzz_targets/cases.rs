//! Bytes as a reference-cases file (the JSON `udq eval` reads): parsing it for a 2- and
//! a 7-joint chain, and evaluating what parses on the two-link arm, must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

const ARM: &str = include_str!("../../codegen/tests/data/two_link.urdf");

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = udq::cases::parse_cases(&text, 7);
    if let Ok((_, inputs)) = udq::cases::parse_cases(&text, 2) {
        let model = udq::runtime::model::chain_from_urdf_str(ARM, "base", "tool")
            .expect("the template arm reads");
        let mut kd = udq::runtime::GenericChain::new(model.clone());
        let out = udq::cases::evaluate_all(&mut kd, &inputs);
        let _ = udq::cases::failure_report(&kd, &out);
        let _ = udq::cases::to_json("arm", "arm.urdf", &model, &inputs, &out);
    }
});
