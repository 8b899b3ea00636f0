//! Bytes as an experiment configuration (`udq track --config`): parsing, and setting the
//! experiment up on the two-link arm (trajectory, rates, IK of the start), must never
//! panic or hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

const ARM: &str = include_str!("../../codegen/tests/data/two_link.urdf");

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(cfg) = udq::experiment::parse_config(&text, "fuzz") {
        let model = udq::runtime::model::chain_from_urdf_str(ARM, "base", "tool")
            .expect("the template arm reads");
        let _ = udq::experiment::setup("two_link", model, cfg);
    }
});
