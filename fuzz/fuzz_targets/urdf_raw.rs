//! Raw bytes as a URDF: the reader must return a model or a typed error, never panic,
//! abort or hang, whatever the input.
#![no_main]
use libfuzzer_sys::fuzz_target;
#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for (base, tip) in [("base", "tool"), ("world", "l1")] {
        if let Ok(model) = udq::runtime::model::chain_from_urdf_str(&text, base, tip) {
            common::exercise(model);
        }
    }
});
