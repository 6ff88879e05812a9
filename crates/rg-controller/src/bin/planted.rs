//! `rg-controller-planted`: `rg-controller` with one allocation planted in its loop (feature
//! `planted-allocation`, see `rg_controller::runner::planted`), for `tests/verdicts.rs` only.
//! It is the same source file as `rg-controller`'s; the feature is off in every other build.
#[path = "../main.rs"]
mod controller;

fn main() {
    controller::main();
}
