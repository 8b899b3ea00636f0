//! A valid URDF (the two-link arm of the generator's golden test) with the fuzzer's
//! bytes spliced in: the first two bytes choose where, the third how many bytes to cut,
//! the rest is inserted. Mutations stay mostly well-formed, so they reach the graph
//! checks, the numbers and the dynamics rather than stopping in the XML parser.
#![no_main]
use libfuzzer_sys::fuzz_target;
#[path = "common.rs"]
mod common;

const TEMPLATE: &str = include_str!("../../codegen/tests/data/two_link.urdf");

fuzz_target!(|data: &[u8]| {
    if data.len() < 3 {
        return;
    }
    let t = TEMPLATE.as_bytes();
    let at = (usize::from(data[0]) << 8 | usize::from(data[1])) % (t.len() + 1);
    let cut = (usize::from(data[2]) % 32).min(t.len() - at);
    let mut bytes = t[..at].to_vec();
    bytes.extend_from_slice(&data[3..]);
    bytes.extend_from_slice(&t[at + cut..]);
    let text = String::from_utf8_lossy(&bytes);
    if let Ok(model) = udq::runtime::model::chain_from_urdf_str(&text, "base", "tool") {
        common::exercise(model);
    }
});
