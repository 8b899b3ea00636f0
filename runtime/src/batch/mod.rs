//! Batch evaluation: one function of the table on many states per call.
//!
//! [`eval_batch`] takes row-major `(N, len)` arrays, state `k` in row `k` (numpy's C
//! order), inputs and outputs in the order of the function's table entry, exactly as
//! [`Kinodynamics::eval`] takes one state. Generated robots run groups of states through
//! their lane kernels (4 states per instruction with AVX2, 8 with AVX-512, chosen at run
//! time: [`Isa::current`](crate::lanes::Isa::current)); the generic path runs its
//! algorithms state by state. [`BatchOptions::threads`] splits the states between the
//! calling thread and a pool's workers; every state is computed the same way whatever
//! the split, so the results are the same bytes for any thread count.
//!
//! A state that a single call would refuse (a non-finite input, a singular mass matrix)
//! is reported by index with that call's [`EvalError`], its outputs are NaN, and every
//! other state is filled ([`BatchError::States`]). Wrong array lengths and a massless
//! chain refuse the whole call ([`BatchError::Call`]) before anything is written. On one
//! thread a call allocates nothing unless a state fails (`tests/no_alloc.rs`).

mod rows;

pub use rows::{check_massless, lane_rows, row_count, scalar_rows, MAX_ARGS};

#[cfg(feature = "std")]
mod driver;
#[cfg(feature = "std")]
mod pool;
#[cfg(feature = "std")]
pub use driver::{eval_batch, BatchError, BatchOptions, StateError};
