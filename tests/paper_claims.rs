//! The paper's section 5 in two parts:
//! * [`published`]: the qualitative results the paper states, each as an assertion on our runs
//!   of the scenarios in `config/paper/`, as qualitative as the paper puts them;
//! * [`snapshots`]: our own figures of the same runs (`crates/rg-harness/README.md` quotes
//!   them), regression checks, each with its tolerance and why. A change there is a change in
//!   the resolver's arithmetic or in the scenario, to be looked at, not a claim of the paper
//!   broken.
mod common;

use common::run;
use rg_harness::paper::Method;

/// What De Luca & Oriolo publish.
mod published {
    use super::*;

    /// Fig. 2: the pseudo-inverse drives joint 4 past its limit; PG and RG keep every joint
    /// inside.
    #[test]
    fn fig2_ps_violates_the_fourth_joint_limit_and_pg_rg_do_not() {
        let ps = run("fig2", Method::Ps).summary;
        assert!(ps.joint_limit_violated, "PS stays feasible: {ps:?}");
        assert!(ps.max_abs_theta_deg[3] > 90.0, "PS joint 4 peaks at {}°", ps.max_abs_theta_deg[3]);
        for m in [Method::Pg, Method::Rg] {
            let s = run("fig2", m).summary;
            assert!(!s.joint_limit_violated, "{m:?} violates a limit: {s:?}");
            assert!(s.max_abs_theta_deg.iter().all(|t| *t <= 90.0 + 1e-9), "{m:?}: {:?}", s.max_abs_theta_deg);
        }
    }

    /// Fig. 2: RG drives joint 4 off its limit sooner than PG, and keeps it further away early on.
    #[test]
    fn fig2_rg_drives_joint_4_off_its_limit_sooner_than_pg() {
        let rg = run("fig2", Method::Rg);
        let pg = run("fig2", Method::Pg);
        let (k_rg, k_pg) = (rg.summary.first_sample_off_limit[3], pg.summary.first_sample_off_limit[3]);
        let (k_rg, k_pg) = (k_rg.expect("RG leaves the limit"), k_pg.expect("PG leaves the limit"));
        assert!(k_rg < k_pg, "RG leaves at sample {k_rg}, PG at {k_pg}");
        for k in 1..=30 {
            assert!(rg.samples[k].theta[3] < pg.samples[k].theta[3], "sample {k}");
        }
    }

    /// Section 4: the correction (eqs 14–15) is what keeps the end effector on the path.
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

    /// Fig. 4: the pseudo-inverse runs link 4 into the disc; RG (and PG) keep every link clear
    /// while the end effector follows the path.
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
        assert!(rg.max_task_error < 5e-3, "RG task error {}", rg.max_task_error);
    }

    /// Fig. 6: from the same start both reach the maximum of H3 (= 3, at (−45°, 45°, 135°,
    /// −135°)) with the end effector held at the origin, RG in about half PG's iterations, with
    /// (q1, q4) basic throughout.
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
        let (k_rg, k_pg) =
            (rg.summary.iterations_to_converge.expect("RG"), pg.summary.iterations_to_converge.expect("PG"));
        let ratio = k_rg as f64 / k_pg as f64;
        assert!((0.35..=0.65).contains(&ratio), "RG {k_rg} vs PG {k_pg} iterations: ratio {ratio}");
        assert!(rg.summary.iterations_to_99pct < pg.summary.iterations_to_99pct);
        assert!(rg.samples.iter().all(|s| s.basis == "1-4"));
    }
}

/// Our figures of the same runs, as `crates/rg-harness/README.md` quotes them: the tolerance of
/// each is the digits printed there (a figure that moves in its last printed digit is a table
/// to update), counts and samples exactly (they are integers of a deterministic run).
mod snapshots {
    use super::*;

    /// README: PS's joint 4 peaks at 115.6° (to its 0.1°); RG leaves the limit at sample 1, PG
    /// at 4.
    #[test]
    fn fig2_peaks_and_samples() {
        let ps = run("fig2", Method::Ps).summary;
        assert!((ps.max_abs_theta_deg[3] - 115.6).abs() < 0.05, "PS joint 4 peaks at {}°", ps.max_abs_theta_deg[3]);
        let (rg, pg) = (run("fig2", Method::Rg).summary, run("fig2", Method::Pg).summary);
        assert_eq!((rg.first_sample_off_limit[3], pg.first_sample_off_limit[3]), (Some(1), Some(4)));
    }

    /// README: the scheme as printed (best basis at every step, ties kept) changes basis three
    /// times; max task errors 3.71e-6 (RG) and 1.93e-7 (PG), to their printed three digits; no
    /// degenerate step; the first basis (q3, q4), the best conditioned at the start (|det J_a|
    /// = 1).
    #[test]
    fn fig2_basis_changes_and_task_errors() {
        let rg = run("fig2", Method::Rg);
        assert_eq!(rg.summary.basis_changes, 3, "{:?}", rg.summary);
        let pg = run("fig2", Method::Pg).summary;
        assert!((pg.max_task_error - 1.93e-7).abs() < 0.005e-7, "PG max task error {}", pg.max_task_error);
        assert!(
            (rg.summary.max_task_error - 3.71e-6).abs() < 0.005e-6,
            "RG max task error {}",
            rg.summary.max_task_error
        );
        assert_eq!(rg.summary.degenerate_steps, 0);
        assert_eq!(rg.samples[0].basis, "3-4");
    }

    /// README: link 4's clearance from fig 4's disc, PS −0.100, PG +0.024, RG +0.034 (to the
    /// printed 1e-3).
    #[test]
    fn fig4_link_4_clearances() {
        for (m, want) in [(Method::Ps, -0.100), (Method::Pg, 0.024), (Method::Rg, 0.034)] {
            let d = run("fig4", m).summary.min_link_obstacle_distance.expect("fig4 has a disc")[3];
            assert!((d - want).abs() < 0.0005, "{m:?} link 4 clearance {d} (quoted {want})");
        }
    }

    /// README: 99 % of the way to H3 = 3 in 4 iterations for RG and 8 for PG; within 1e-6 of it
    /// in 7 and 14; RG never changes basis.
    #[test]
    fn fig6_iterations() {
        let (rg, pg) = (run("fig6", Method::Rg).summary, run("fig6", Method::Pg).summary);
        assert_eq!((rg.iterations_to_99pct, pg.iterations_to_99pct), (Some(4), Some(8)));
        assert_eq!((rg.iterations_to_converge, pg.iterations_to_converge), (Some(7), Some(14)));
        assert_eq!(rg.basis_changes, 0);
    }
}
