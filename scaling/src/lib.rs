//! The synthetic chains of `build.rs`, generated, with their generation statistics.

include!(concat!(env!("OUT_DIR"), "/chains.rs"));
include!(concat!(env!("OUT_DIR"), "/stats.rs"));

/// Each chain as `(name, generated implementation, its constant model)`.
pub fn chains() -> Vec<(
    &'static str,
    Box<dyn udq_runtime::Kinodynamics>,
    &'static udq_runtime::ConstChain,
)> {
    vec![
        ("chain6", Box::new(chain6::Robot), &chain6::MODEL),
        ("chain12", Box::new(chain12::Robot), &chain12::MODEL),
        ("chain24", Box::new(chain24::Robot), &chain24::MODEL),
        ("chain48", Box::new(chain48::Robot), &chain48::MODEL),
    ]
}
