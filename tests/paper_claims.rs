//! The qualitative results of the paper's section 5, each as an assertion on our runs of the
//! scenarios in `config/paper/`.
mod common;

use common::run;
use rg_harness::paper::Method;

#[test]
fn fig2_ps_violates_the_fourth_joint_limit_and_pg_rg_do_not() {
    let ps = run("fig2", Method::Ps).summary;
    assert!(ps.joint_limit_violated, "PS stays feasible: {ps:?}");
    assert!(
        (ps.max_abs_theta_deg[3] - 115.6).abs() < 0.05,
        "PS joint 4 peaks at {}° (README: 115.6°)",
        ps.max_abs_theta_deg[3]
    );
    for m in [Method::Pg, Method::Rg] {
        let s = run("fig2", m).summary;
        assert!(!s.joint_limit_violated, "{m:?} violates a limit: {s:?}");
        assert!(s.max_abs_theta_deg.iter().all(|t| *t <= 90.0 + 1e-9), "{m:?}: {:?}", s.max_abs_theta_deg);
    }
}

#[test]
fn fig2_rg_drives_joint_4_off_its_limit_sooner_than_pg() {
    let rg = run("fig2", Method::Rg);
    let pg = run("fig2", Method::Pg);
    let (k_rg, k_pg) = (rg.summary.first_sample_off_limit[3], pg.summary.first_sample_off_limit[3]);
    let (k_rg, k_pg) = (k_rg.expect("RG leaves the limit"), k_pg.expect("PG leaves the limit"));
    assert!(k_rg < k_pg, "RG leaves at sample {k_rg}, PG at {k_pg}");
    assert_eq!((k_rg, k_pg), (1, 4), "the README's samples");
    // And it stays further from the limit over the first part of the path.
    for k in 1..=30 {
        assert!(rg.samples[k].theta[3] < pg.samples[k].theta[3], "sample {k}");
    }
}

#[test]
fn fig2_basis_changes_and_the_task_error_stays_small_with_correction() {
    let rg = run("fig2", Method::Rg).summary;
    // The scheme as printed (best basis at every step, ties kept): three changes, 3.7e-6.
    assert_eq!(rg.basis_changes, 3, "{rg:?}");
    let pg = run("fig2", Method::Pg).summary;
    assert!((pg.max_task_error - 1.93e-7).abs() < 0.01e-7, "PG max task error {} (README 1.9e-7)", pg.max_task_error);
    assert!((rg.max_task_error - 3.71e-6).abs() < 0.01e-6, "max task error {}", rg.max_task_error);
    assert_eq!(rg.degenerate_steps, 0);
    // The first basis is the best-conditioned one at the start, (q3, q4): |det J_a| = 1.
    assert_eq!(run("fig2", Method::Rg).samples[0].basis, "3-4");
}

#[test]
fn fig2_correction_is_what_keeps_the_path() {
    let mut sc = common::scenario("fig2");
    sc.resolver.correction = false;
    let open = rg_harness::paper::run(&sc, Method::Rg).expect("fig2").summary;
    let closed = run("fig2", Method::Rg).summary;
    assert!(
        closed.final_task_error < open.final_task_error / 10.0,
        "{} vs {}",
        closed.final_task_error,
        open.final_task_error
    );
}

#[test]
fn fig4_ps_hits_the_disc_and_rg_does_not() {
    let ps = run("fig4", Method::Ps).summary;
    let rg = run("fig4", Method::Rg).summary;
    let pg = run("fig4", Method::Pg).summary;
    let ps_d = ps.min_link_obstacle_distance.expect("fig4 has a disc");
    let rg_d = rg.min_link_obstacle_distance.expect("fig4 has a disc");
    let pg_d = pg.min_link_obstacle_distance.expect("fig4 has a disc");
    assert!(ps_d[3] < 0.0, "PS link 4 clearance {}", ps_d[3]);
    assert!(rg_d.iter().all(|d| *d > 0.0), "RG clearances {rg_d:?}");
    assert!(pg_d.iter().all(|d| *d > 0.0), "PG clearances {pg_d:?}");
    // The README's link-4 clearances: PS −0.100, PG +0.024, RG +0.034.
    for (d, want) in [(ps_d[3], -0.100), (pg_d[3], 0.024), (rg_d[3], 0.034)] {
        assert!((d - want).abs() < 0.0005, "link 4 clearance {d} (README {want})");
    }
    assert!(rg.max_task_error < 5e-3, "RG task error {}", rg.max_task_error);
}

#[test]
fn fig6_both_reach_maximum_manipulability_and_rg_in_about_half_the_iterations() {
    let rg = run("fig6", Method::Rg);
    let pg = run("fig6", Method::Pg);
    let target = [-45.0f64, 45.0, 135.0, -135.0];
    for r in [&rg, &pg] {
        let last = r.samples.last().expect("samples");
        for (q, t) in last.q.iter().zip(target) {
            let d = (q.to_degrees() - t).rem_euclid(360.0);
            assert!(d.min(360.0 - d) < 0.01, "{:?}: {:?}", r.summary.method, last.q);
        }
        assert!((r.summary.h_final - 3.0).abs() < 1e-9);
        assert!(r.summary.max_task_error < 1e-9, "the end effector must stay at the origin");
    }
    let (k_rg, k_pg) = (rg.summary.iterations_to_converge.expect("RG"), pg.summary.iterations_to_converge.expect("PG"));
    let ratio = k_rg as f64 / k_pg as f64;
    assert!((0.35..=0.65).contains(&ratio), "RG {k_rg} vs PG {k_pg} iterations: ratio {ratio}");
    assert!(rg.summary.iterations_to_99pct < pg.summary.iterations_to_99pct);
    // The bare scheme: 99 % of the way to H3 = 3 in 4 iterations for RG, 8 for PG; within
    // 1e-6 of it in 7 and 14.
    assert_eq!((rg.summary.iterations_to_99pct, pg.summary.iterations_to_99pct), (Some(4), Some(8)));
    assert_eq!((k_rg, k_pg), (7, 14));
    // The basic joints are (q1, q4) throughout, as in the paper.
    assert_eq!(rg.summary.basis_changes, 0);
    assert!(rg.samples.iter().all(|s| s.basis == "1-4"));
}
