//! Bytes as a robot manifest (`robots.toml`): parsing must never panic, and entries that
//! parse name URDFs that do not exist here, which must be an error, not a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let dir = std::path::Path::new("/nonexistent-udq-fuzz/robots.toml");
    if let Ok(m) = udq_codegen::Manifest::parse(&text, dir) {
        for e in &m.robots {
            let _ = e.load_model();
        }
    }
});
