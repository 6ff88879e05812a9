//! The URDF loader: the shipped URDFs against the Robotics Toolbox for Python's own URDF parser
//! (`fixtures/urdf.txt` from `fixtures/gen_urdf_fixtures.py`), the Panda URDF against the DH
//! model, and every refusal naming its joint.
mod fixture;

use rg_core::chain::{panda, JointKind};
use rg_core::urdf::{chain_from_urdf, serial_chain_between, UrdfError};
use rg_core::Vector;

const PANDA: &str = include_str!("../../../config/robots/panda.urdf");
const IIWA: &str = include_str!("../../../config/robots/iiwa14.urdf");
const RAIL: &str = include_str!("../../../config/robots/panda_rail.urdf");
const PANDA_INERTIAL: &str = include_str!("../../../config/robots/panda_inertial.urdf");

#[test]
fn shipped_urdfs_match_the_robotics_toolbox() {
    let (panda_urdf, iiwa_urdf) = (chain_from_urdf::<7>(PANDA, None), chain_from_urdf::<7>(IIWA, None));
    let (panda_urdf, iiwa_urdf) = (panda_urdf.expect("loads"), iiwa_urdf.expect("loads"));
    let checked = fixture::check_all(include_str!("fixtures/urdf.txt"), |file| match file {
        "panda.urdf" => panda_urdf,
        "iiwa14.urdf" => iiwa_urdf,
        other => panic!("unknown file {other}"),
    });
    assert_eq!(checked, 16);
}

/// `panda.urdf`, and the Panda with masses for a dynamic plant (`panda_inertial.urdf`, to its
/// flange `panda_link8`), are the DH model: the same kinematics and limits.
#[test]
fn the_panda_urdf_is_the_dh_model() {
    let dh = panda();
    for (text, tip) in [(PANDA, None), (PANDA_INERTIAL, Some("panda_link8"))] {
        let urdf = chain_from_urdf::<7>(text, tip).expect("loads");
        for q in [[0.0; 7], [0.3, -0.8, 1.1, -2.0, 0.4, 1.9, -1.2], [-2.5, 1.5, -2.2, -0.3, 2.7, 3.5, 2.8]] {
            let q = Vector::<7>::from_column_slice(&q);
            let (a, b) = (urdf.kinematics(&q), dh.kinematics(&q));
            assert!((a.pose.p - b.pose.p).norm() < 1e-14 && (a.pose.r - b.pose.r).norm() < 1e-14);
            assert!((a.jacobian - b.jacobian).norm() < 1e-14);
        }
        for (u, d) in urdf.limits.iter().zip(dh.limits.iter()) {
            assert_eq!((u.lower, u.upper, u.velocity), (d.lower, d.upper, d.velocity));
        }
    }
}

fn robot(joints: &str) -> String {
    format!("<robot name=\"t\">{joints}</robot>")
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>\
         <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint>"
    )
}

#[test]
fn refusals_name_the_joint_or_link() {
    // A gripper's two fingers: a tree.
    let mut fingers = PANDA.replace("</robot>", "");
    fingers += &joint("finger_left", "revolute", "panda_link8", "left");
    fingers += &joint("finger_right", "revolute", "panda_link8", "right");
    fingers += "</robot>";
    match chain_from_urdf::<7>(&fingers, None) {
        Err(UrdfError::Tree { link, joints }) => {
            assert_eq!(link, "panda_link8");
            assert_eq!(joints, ["finger_left", "finger_right"]);
        }
        other => panic!("{other:?}"),
    }
    // Naming a tip picks the branch: then the chain has 8 joints.
    let err = chain_from_urdf::<7>(&fingers, Some("left")).unwrap_err();
    assert!(matches!(err, UrdfError::JointCount { found: 8, expected: 7, .. }), "{err}");
    assert!(chain_from_urdf::<8>(&fingers, Some("left")).is_ok());

    for kind in ["floating", "planar"] {
        let text = robot(&(joint("j1", "revolute", "a", "b") + &joint("free", kind, "b", "c")));
        let err = chain_from_urdf::<2>(&text, None).unwrap_err();
        assert_eq!(err, UrdfError::Unsupported { joint: "free".into(), kind: kind.into() });
        assert!(err.to_string().contains("`free`") && err.to_string().contains(kind), "{err}");
    }

    let no_limit = robot("<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>");
    assert!(matches!(chain_from_urdf::<1>(&no_limit, None), Err(UrdfError::BadJoint { joint, .. }) if joint == "j"));
    let bad_xyz = robot(&joint("j", "revolute", "a", "b").replace("<axis xyz=\"0 0 1\"/>", "<origin xyz=\"0 x 0\"/>"));
    let err = chain_from_urdf::<1>(&bad_xyz, None).unwrap_err();
    assert!(matches!(&err, UrdfError::BadJoint { joint, .. } if joint == "j"), "{err}");
    assert!(err.to_string().contains("origin xyz"), "{err}");
    let reversed =
        robot(&joint("j", "revolute", "a", "b").replace("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""));
    assert!(matches!(chain_from_urdf::<1>(&reversed, None), Err(UrdfError::BadJoint { .. })));
    assert!(matches!(chain_from_urdf::<1>("<robot", None), Err(UrdfError::Xml(_))));
    assert!(matches!(chain_from_urdf::<1>("<model/>", None), Err(UrdfError::NotARobot(_))));
    let cycle = robot(&(joint("j1", "revolute", "a", "b") + &joint("j2", "revolute", "b", "a")));
    assert!(matches!(chain_from_urdf::<2>(&cycle, None), Err(UrdfError::Roots(_))));
    assert!(matches!(chain_from_urdf::<7>(PANDA, Some("nowhere")), Err(UrdfError::NoSuchTip(_))));
    let slide =
        robot(&joint("slide", "prismatic", "a", "b").replace("<limit lower=\"-1\" upper=\"1\" velocity=\"1\"/>", ""));
    let err = chain_from_urdf::<1>(&slide, None).unwrap_err();
    assert!(matches!(&err, UrdfError::BadJoint { joint, .. } if joint == "slide"), "{err}");
    assert!(err.to_string().contains("a prismatic joint needs <limit>"), "{err}");
    // A base that is no link; a tip above the base.
    let err = serial_chain_between(RAIL, Some("nowhere"), None).unwrap_err();
    assert_eq!(err.to_string(), "base link `nowhere` is not a link of the URDF");
    let err = serial_chain_between(RAIL, Some("panda_link3"), Some("panda_link1")).unwrap_err();
    assert_eq!(err.to_string(), "tip link `panda_link1` is not below base link `panda_link3`");
}

/// The Panda on a rail: the prismatic joint carries the Panda along the rail's x axis, in
/// metres with its own limits; `base = "panda_link0"` cuts the rail off and gives the Panda,
/// `tip` picks its end.
#[test]
fn prismatic_joints_and_a_base_link() {
    let rail = serial_chain_between(RAIL, None, None).expect("loads");
    assert_eq!(rail.kinds[0], JointKind::Prismatic);
    assert!(rail.kinds[1..].iter().all(|k| *k == JointKind::Revolute));
    assert_eq!(rail.names[0], "rail");
    assert_eq!((rail.limits[0].lower, rail.limits[0].upper, rail.limits[0].velocity), (-0.6, 0.6, 0.5));
    let rail = rail.chain::<8>().expect("8 joints");
    let dh = panda();
    for (d, q) in [
        (0.0, [0.0; 7]),
        (0.45, [0.3, -0.8, 1.1, -2.0, 0.4, 1.9, -1.2]),
        (-0.6, [-2.5, 1.5, -2.2, -0.3, 2.7, 3.5, 2.8]),
    ] {
        let q7 = Vector::<7>::from_column_slice(&q);
        let q8 = Vector::<8>::from_fn(|i, _| if i == 0 { d } else { q[i - 1] });
        let (a, b) = (rail.kinematics(&q8), dh.kinematics(&q7));
        assert!((a.pose.p - b.pose.p - Vector::<3>::new(d, 0.0, 0.1)).norm() < 1e-14, "{:?}", a.pose.p);
        assert!((a.pose.r - b.pose.r).norm() < 1e-14);
        assert!((a.jacobian.fixed_columns::<7>(1) - b.jacobian).norm() < 1e-14);
        assert!((a.jacobian.column(0) - nalgebra::Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).norm() < 1e-15);
    }
    let cut = serial_chain_between(RAIL, Some("panda_link0"), None).expect("loads").chain::<7>().expect("7");
    let q = Vector::<7>::from_column_slice(&[0.3, -0.8, 1.1, -2.0, 0.4, 1.9, -1.2]);
    assert!((cut.pose(&q).p - dh.pose(&q).p).norm() < 1e-14);
    let wrist = serial_chain_between(RAIL, Some("panda_link0"), Some("panda_link5")).expect("loads");
    assert_eq!(wrist.joints(), 5);
}

/// Axes other than +z (the iiwa URDF has ±y) and continuous joints.
#[test]
fn any_axis_and_continuous_joints() {
    let text = robot(
        "<joint name=\"j\" type=\"continuous\"><origin xyz=\"0.1 0.2 0.3\" rpy=\"0.3 -0.2 0.1\"/>\
         <parent link=\"a\"/><child link=\"b\"/><axis xyz=\"1 2 -2\"/></joint>\
         <joint name=\"t\" type=\"fixed\"><origin xyz=\"0.5 0 0\"/><parent link=\"b\"/><child link=\"c\"/></joint>",
    );
    let chain = chain_from_urdf::<1>(&text, None).expect("loads");
    assert!(chain.limits[0].lower == f64::NEG_INFINITY && chain.limits[0].upper == f64::INFINITY);
    let k = chain.kinematics(&Vector::<1>::new(0.7));
    // The angular Jacobian is the axis in the base frame: origin rotation times (1, 2, −2)/3.
    let origin = rg_core::chain::Transform::from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.2, 0.1]);
    let axis = origin.r * Vector::<3>::new(1.0, 2.0, -2.0) / 3.0;
    assert!((k.jacobian.fixed_view::<3, 1>(3, 0) - axis).norm() < 1e-14);
    // The tool point turns about that axis through the joint origin.
    let arm = origin.r * Vector::<3>::new(0.5, 0.0, 0.0);
    let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.7);
    assert!((k.pose.p - (origin.p + rot * arm)).norm() < 1e-14);
}

mod bad_input {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Any text gives a chain or an error, never a panic; an error says what it is about.
        #[test]
        fn arbitrary_text_never_panics(text in ".{0,400}") {
            if let Err(e) = chain_from_urdf::<7>(&text, None) {
                prop_assert!(!e.to_string().is_empty());
            }
        }

        /// The Panda URDF with one attribute value replaced by junk or an extreme number: never a
        /// panic, never a NaN. Refused, the message names the joint whose attribute it was (or
        /// the value now standing there: a renamed joint or link; for a link's, the links). Accepted, a change to a name
        /// or a limit leaves the kinematics the model's (to 1e-12); any other one gives finite FK.
        #[test]
        fn a_corrupted_attribute_is_refused_or_harmless(
            pick in 0usize..200,
            junk in prop_oneof![
                Just("nan".to_string()),
                Just("inf".to_string()),
                Just("-1e999".to_string()),
                Just("".to_string()),
                Just("1 2".to_string()),
                Just("0 0 0".to_string()),
                "[a-z ]{0,6}",
                (-1e6f64..1e6).prop_map(|v| v.to_string()),
            ],
        ) {
            // Replace the value of the `pick`-th attribute (cycling over all of them).
            let spans: Vec<(usize, usize)> = PANDA.match_indices("=\"").filter_map(|(i, _)| {
                let start = i + 2;
                PANDA[start..].find('"').map(|len| (start, start + len))
            }).collect();
            let (a, b) = spans[pick % spans.len()];
            let text = format!("{}{}{}", &PANDA[..a], junk, &PANDA[b..]);
            let attribute = PANDA[..a - 2].rsplit([' ', '<']).next().unwrap_or_default();
            let original = &PANDA[a..b];
            // The joint whose element holds the attribute (or one of its children), if any.
            let open = PANDA[..a].rfind("<joint ");
            let closed = PANDA[..a].rfind("</joint>");
            let joint = open.filter(|o| closed.is_none_or(|c| c < *o)).map(|j| {
                let name = &PANDA[j..];
                let name = &name[name.find("name=\"").map_or(0, |n| n + 6)..];
                name[..name.find('"').unwrap_or(0)].to_string()
            });
            let q = Vector::<7>::from_column_slice(&[0.1, -0.3, 0.2, -1.5, 0.1, 1.2, 0.3]);
            match chain_from_urdf::<7>(&text, None) {
                Ok(chain) => {
                    let k = chain.kinematics(&q);
                    prop_assert!(k.pose.p.iter().chain(k.jacobian.iter()).all(|v| v.is_finite()));
                    if ["name", "effort", "lower", "upper", "velocity"].contains(&attribute) {
                        let model = chain_from_urdf::<7>(PANDA, None).expect("the Panda").kinematics(&q);
                        prop_assert!((k.pose.p - model.pose.p).norm() < 1e-12 && (k.jacobian - model.jacobian).norm() < 1e-12,
                            "{}={:?} changed the kinematics", attribute, junk);
                    }
                }
                Err(e) => {
                    let m = e.to_string();
                    // A link's attribute: the error is about the link structure (roots, a tree).
                    // A joint's parent or child renamed: the same, the structure no longer holds.
                    let structural = joint.is_none() || attribute == "link";
                    let named = (structural && m.contains("link"))
                        || joint.as_ref().is_some_and(|j| m.contains(j.as_str()))
                        || (!junk.trim().is_empty() && m.contains(junk.trim()))
                        || m.contains(original);
                    prop_assert!(named, "{}=\"{}\" (was {:?} in joint {:?}): {}", attribute, junk, original, joint, m);
                }
            }
        }
    }
}
