//! The wall clock the explorer reads (frame pacing, compute times, the stream's settling):
//! `std::time::Instant` natively; in a browser `web_time::Instant`, the page's
//! `performance.now()`, since `std::time::Instant::now` panics on wasm32-unknown-unknown.

#[cfg(not(target_arch = "wasm32"))]
pub use std::time::Instant;
#[cfg(target_arch = "wasm32")]
pub use web_time::Instant;
