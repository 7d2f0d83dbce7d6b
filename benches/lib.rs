//! Nothing but a home for the criterion benchmarks (see `frontend.rs`).
