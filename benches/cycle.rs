//! The controller's whole cycle without the IPC around it: `Controller::cycle` (stream
//! interpolation, task speed limit, the step, the joint limiter, the guard, the error and
//! objective at the new reference) on the default job (fig 2, planar, open loop), the Panda's
//! pose job (panda_circle, H1) and the iiwa's position job (H1 + manipulability), both closed
//! loop with an ideal plant, in one run. One setpoint per cycle along the scenario's path, as
//! the main job streams it.
//!
//! The ideal plant reports the reference itself, so the step starts from the posture the cycle
//! measured its error at and reuses those frames. `cycle/panda_circle_pose_lagging` feeds the
//! Panda's job a state one cycle behind the reference, as a real servo's is: every step then
//! runs its own forward kinematics at the measured posture.
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rg_config::system::{ControllerConfig, Mode};
use rg_config::Scenario;
use rg_core::kinematics::Kinematics;
use rg_core::objective::Objective;
use rg_harness::bench::hot::{HotCycle, HotPlant as Plant};
use rg_ipc::messages::status;
use rg_model::Model;

fn scenario(rel: &str) -> Scenario {
    Scenario::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config").join(rel)).expect(rel)
}

/// One cycle per iteration at 1 kHz, a fresh setpoint each, the path walked forth and back
/// ([`HotCycle`], which `rg-harness bench` times too).
fn bench_cycle<K, O, const N: usize, const M: usize, const R: usize>(
    c: &mut Criterion,
    name: &str,
    sc: &Scenario,
    model: Model<K, O, N, M>,
    plant: Plant,
) where
    K: Kinematics<N, M>,
    O: Objective<N, K::Data>,
{
    let mode = if plant == Plant::None { Mode::OpenLoop } else { Mode::ClosedLoop };
    let cfg = ControllerConfig { rate_hz: 1000.0, mode, ..ControllerConfig::default() };
    let mut hot = HotCycle::<K, O, N, M, R>::new(model, cfg.settings(sc.alpha), plant);
    c.bench_function(name, |b| b.iter(|| black_box(hot.once())));
    // A bench of a stale, faulted or braking controller would time the wrong branch (a bench
    // left out by a filter ran no cycle).
    let reference = hot.reference();
    let off_path = status::STALE | status::FAULT | status::GUARD_TRIPPED | status::SHUTDOWN | status::DEGENERATE;
    assert!(reference.seq == 0 || reference.status & off_path == 0, "{name}: status {:#x}", reference.status);
}

fn cycles(c: &mut Criterion) {
    let fig2 = scenario("paper/fig2.toml");
    bench_cycle::<_, _, 4, 2, 2>(c, "cycle/fig2_planar", &fig2, fig2.planar_model::<4>().expect("fig2"), Plant::None);
    let panda = scenario("robots/panda_circle.toml");
    let pose = panda.pose_model().expect("panda");
    bench_cycle::<_, _, 7, 6, 1>(c, "cycle/panda_circle_pose", &panda, pose.clone(), Plant::Ideal);
    bench_cycle::<_, _, 7, 6, 1>(c, "cycle/panda_circle_pose_lagging", &panda, pose, Plant::Lagging);
    let iiwa = scenario("robots/iiwa14_position.toml");
    bench_cycle::<_, _, 7, 3, 4>(
        c,
        "cycle/iiwa14_position_h1_manip",
        &iiwa,
        iiwa.position_model().expect("iiwa"),
        Plant::Ideal,
    );
}

criterion_group!(benches, cycles);
criterion_main!(benches);
