//! Workspace root of `reduced-gradient`. The code lives in `crates/`; this package holds the
//! cross-crate tests (`tests/`) and the criterion benches (`benches/`).
#![deny(missing_docs)]
