//! The shipped spatial scenarios (`config/robots/*.toml`) run offline with the bare resolvers:
//! what the README publishes about each is asserted here.
use rg_harness::paper::Method;

mod common;

fn summary(name: &str, m: Method) -> rg_harness::paper::Summary {
    common::run(name, m).summary
}

/// The 6-D circle: PS leaves the Panda's joint limits (joint 6), RG and PG with H1 stay more
/// than 0.1 rad inside, to 1e-9 m and 1e-8 rad.
#[test]
fn on_the_panda_circle_ps_leaves_the_limits_and_rg_stays_inside() {
    let (ps, rg, pg) =
        (summary("panda_circle", Method::Ps), summary("panda_circle", Method::Rg), summary("panda_circle", Method::Pg));
    assert!(ps.joint_limit_violated && ps.min_limit_margin < -0.3, "{ps:?}");
    for s in [&rg, &pg] {
        assert!(!s.joint_limit_violated && s.min_limit_margin > 0.1, "{s:?}");
        assert!(s.max_task_error < 1e-9 && s.max_orientation_error < 1e-8, "{s:?}");
        assert!(s.h_final > s.h_initial, "{s:?}");
    }
}

/// The pose line turns the orientation by 0.5 rad on SO(3) (from a rotation vector near π):
/// tracked to 1e-10.
#[test]
fn the_panda_pose_line_with_a_rotation_is_tracked() {
    let rg = summary("panda_line", Method::Rg);
    assert!(rg.max_task_error < 1e-10 && rg.max_orientation_error < 1e-10, "{rg:?}");
    assert_eq!(rg.degenerate_steps, 0);
}

/// The iiwa's position task (four redundant degrees of freedom) and the URDF arm's self-motion:
/// tracked, inside the limits, H raised.
#[test]
fn the_iiwa_position_circle_and_the_urdf_self_motion_raise_h_inside_the_limits() {
    for name in ["iiwa14_position", "iiwa14_urdf_hold"] {
        let rg = summary(name, Method::Rg);
        assert!(!rg.joint_limit_violated && rg.min_limit_margin > 0.1, "{name}: {rg:?}");
        assert!(rg.max_task_error < 1e-8 && rg.max_orientation_error < 1e-8, "{name}: {rg:?}");
        assert!(rg.h_final > rg.h_initial + 0.005, "{name}: {rg:?}");
    }
}
