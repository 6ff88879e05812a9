//! A serial [`Chain`] from a URDF document (feature `urdf`; start-up only, it allocates).
//!
//! What is accepted:
//! * `revolute` joints (a `<limit>` with `lower`, `upper`, `velocity` is required, as the URDF
//!   spec says) and `continuous` joints (no position limits: `±∞`, which
//!   [`crate::objective::JointRange`] ignores); any `<axis>` (default `1 0 0`, normalised);
//! * `prismatic` joints (rails, lifts: [`JointKind::Prismatic`]), with a required `<limit>` in
//!   m and m/s;
//! * `fixed` joints, folded into the next joint's origin or into the tool;
//! * side branches made of fixed joints only (sensor or `base` frames), which are skipped.
//!
//! The chain runs from the root link, or from a `base` link ([`serial_chain_between`]), to a
//! `tip` link or to the end of the one branch with moving joints. Its poses are in the base
//! link's frame.
//!
//! What is refused, naming the joint or link: `floating`, `planar` (or unknown) joints on the
//! chain; a link whose child joints lead to moving joints along two branches (a tree, e.g. a
//! gripper's two fingers) unless a `tip` link picks the branch; a `base` or `tip` that is not a
//! link, or a `tip` not below the `base`; bad numbers; a count of moving joints other than `N`.
//!
//! The axis is handled at load time: joint `i`'s origin is followed by a rotation `A` taking z
//! to the axis, and `Aᵀ` starts the next origin, so the chain still turns about its frames' z
//! axes and FK costs exactly what a DH model costs.
use std::collections::HashMap;
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

use crate::chain::{Chain, JointKind, JointLimits, Transform};
use crate::{Matrix, Vector};

/// Why a URDF document gives no chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The text is not well-formed XML.
    #[error("not XML: {0}")]
    Xml(String),
    /// The root element is not `<robot>`.
    #[error("the root element is <{0}>, not <robot>")]
    NotARobot(String),
    /// A joint is malformed: a missing parent/child/limit, a bad number, a zero axis.
    #[error("joint `{joint}`: {what}")]
    BadJoint {
        /// The joint's name.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// A joint of a type the chain cannot represent lies on the chain.
    #[error("joint `{joint}` is `{kind}`: only revolute, continuous, prismatic and fixed joints are supported")]
    Unsupported {
        /// The joint's name.
        joint: String,
        /// Its `type` attribute.
        kind: String,
    },
    /// The kinematic tree branches into several moving branches.
    #[error("link `{link}` branches into joints {joints:?}, more than one leading to moving joints: not a serial chain (name a tip link to pick one)")]
    Tree {
        /// The link where the tree branches.
        link: String,
        /// The child joints of the moving branches.
        joints: Vec<String>,
    },
    /// No link is the root (a cycle), or several are.
    #[error("expected one root link (a link no joint has as child), found {0:?}")]
    Roots(Vec<String>),
    /// The requested tip link is not below the root (or the base).
    #[error("tip link `{0}` is not reached from the root link")]
    NoSuchTip(String),
    /// The requested base link is not a link of the document.
    #[error("base link `{0}` is not a link of the URDF")]
    NoSuchBase(String),
    /// The requested tip link is not below the requested base link.
    #[error("tip link `{tip}` is not below base link `{base}`")]
    TipNotBelowBase {
        /// The tip.
        tip: String,
        /// The base.
        base: String,
    },
    /// The chain's number of moving joints is not the model's `N`.
    #[error("the chain has {found} moving joints ({names:?}), the model needs {expected}")]
    JointCount {
        /// Moving joints found.
        found: usize,
        /// `N`.
        expected: usize,
        /// Their names, base to tip.
        names: Vec<String>,
    },
}

struct Joint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    origin: Transform,
    axis: [f64; 3],
    limit: Option<(f64, f64, f64)>,
}

fn numbers(joint: &str, attr: &str, text: Option<&str>, default: [f64; 3]) -> Result<[f64; 3], UrdfError> {
    let Some(text) = text else { return Ok(default) };
    let bad =
        || UrdfError::BadJoint { joint: joint.into(), what: format!("`{attr}` needs three numbers, got {text:?}") };
    let v: Vec<f64> = text.split_whitespace().map(|t| t.parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad())?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([a, b, c]),
        _ => Err(bad()),
    }
}

fn number(joint: &str, attr: &str, text: Option<&str>) -> Result<Option<f64>, UrdfError> {
    text.map(|t| {
        t.trim().parse::<f64>().ok().filter(|v| !v.is_nan()).ok_or_else(|| UrdfError::BadJoint {
            joint: joint.into(),
            what: format!("`{attr}` is not a number: {t:?}"),
        })
    })
    .transpose()
}

fn parse_joint(node: roxmltree::Node<'_, '_>) -> Result<Joint, UrdfError> {
    let name = node.attribute("name").unwrap_or("<unnamed>").to_string();
    let bad = |what: &str| UrdfError::BadJoint { joint: name.clone(), what: what.into() };
    let child_elem = |tag: &str| node.children().find(|c| c.has_tag_name(tag));
    let link_of = |tag: &str| {
        child_elem(tag)
            .and_then(|e| e.attribute("link"))
            .map(str::to_string)
            .ok_or_else(|| bad(&format!("no <{tag} link=..>")))
    };
    let kind = node.attribute("type").ok_or_else(|| bad("no `type`"))?.to_string();
    let (parent, child) = (link_of("parent")?, link_of("child")?);
    let origin = child_elem("origin");
    let xyz = numbers(&name, "origin xyz", origin.and_then(|o| o.attribute("xyz")), [0.0; 3])?;
    let rpy = numbers(&name, "origin rpy", origin.and_then(|o| o.attribute("rpy")), [0.0; 3])?;
    let axis = numbers(&name, "axis xyz", child_elem("axis").and_then(|a| a.attribute("xyz")), [1.0, 0.0, 0.0])?;
    let limit = match child_elem("limit") {
        None => None,
        Some(l) => {
            let lower = number(&name, "limit lower", l.attribute("lower"))?.unwrap_or(0.0);
            let upper = number(&name, "limit upper", l.attribute("upper"))?.unwrap_or(0.0);
            let velocity = number(&name, "limit velocity", l.attribute("velocity"))?
                .ok_or_else(|| bad("<limit> without `velocity`"))?;
            Some((lower, upper, velocity))
        }
    };
    Ok(Joint { name, kind, parent, child, origin: Transform::from_xyz_rpy(xyz, rpy), axis, limit })
}

/// A rotation whose third column is the unit vector `a` (identity for `+z`, exactly).
fn align_z(a: &Vector<3>) -> Matrix<3, 3> {
    let c = a[2];
    if a[0] == 0.0 && a[1] == 0.0 {
        return if c > 0.0 { Matrix::<3, 3>::identity() } else { Transform::rot_x(core::f64::consts::PI).r };
    }
    // Rodrigues for z → a: R = I + [v]× + [v]×² / (1 + c), v = z × a, c = z·a (c > −1 here).
    let v = Vector::<3>::new(-a[1], a[0], 0.0);
    let k = Matrix::<3, 3>::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0);
    Matrix::<3, 3>::identity() + k + k * k / (1.0 + c)
}

fn is_moving(kind: &str) -> bool {
    kind != "fixed"
}

/// The serial chain of a URDF document, from its root link to `tip` (or, without a tip, to the
/// end of the one branch with moving joints; see the module docs).
pub fn chain_from_urdf<const N: usize>(text: &str, tip: Option<&str>) -> Result<Chain<N>, UrdfError> {
    serial_chain_from_urdf(text, tip)?.chain()
}

/// A URDF's serial chain with its joint count known at run time (what [`Chain::new`] takes, as
/// lists).
#[derive(Debug, Clone, PartialEq)]
pub struct SerialChain {
    /// Each moving joint's origin (see [`Chain::new`]).
    pub origins: Vec<Transform>,
    /// The end frame after the last moving joint.
    pub tool: Transform,
    /// Each moving joint's limits (rad or m, per [`SerialChain::kinds`]).
    pub limits: Vec<JointLimits>,
    /// Each moving joint's kind.
    pub kinds: Vec<JointKind>,
    /// The moving joints' names, base to tip.
    pub names: Vec<String>,
}

impl SerialChain {
    /// The number of moving joints.
    pub fn joints(&self) -> usize {
        self.origins.len()
    }

    /// The chain as an `N`-joint model ([`UrdfError::JointCount`] for another count).
    pub fn chain<const N: usize>(&self) -> Result<Chain<N>, UrdfError> {
        let count = || UrdfError::JointCount { found: self.joints(), expected: N, names: self.names.clone() };
        let origins: [Transform; N] = self.origins.clone().try_into().map_err(|_| count())?;
        let limits: [JointLimits; N] = self.limits.clone().try_into().map_err(|_| count())?;
        let kinds: [JointKind; N] = self.kinds.clone().try_into().map_err(|_| count())?;
        Ok(Chain::new(origins, self.tool, limits).with_kinds(kinds))
    }
}

/// [`chain_from_urdf`] for any joint count.
pub fn serial_chain_from_urdf(text: &str, tip: Option<&str>) -> Result<SerialChain, UrdfError> {
    serial_chain_between(text, None, tip)
}

/// The serial chain from link `base` (default: the root) to link `tip` (default: the end of the
/// one moving branch below the base), any joint count.
pub fn serial_chain_between(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<SerialChain, UrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| UrdfError::Xml(e.to_string()))?;
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(UrdfError::NotARobot(robot.tag_name().name().into()));
    }
    let joints: Vec<Joint> =
        robot.children().filter(|n| n.has_tag_name("joint")).map(parse_joint).collect::<Result<_, _>>()?;
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, j) in joints.iter().enumerate() {
        children.entry(j.parent.as_str()).or_default().push(i);
    }
    let is_child: std::collections::HashSet<&str> = joints.iter().map(|j| j.child.as_str()).collect();
    let mut links: Vec<&str> =
        robot.children().filter(|n| n.has_tag_name("link")).filter_map(|n| n.attribute("name")).collect();
    for j in &joints {
        links.push(&j.parent);
    }
    let mut roots: Vec<&str> = links.iter().copied().filter(|l| !is_child.contains(l)).collect();
    roots.sort_unstable();
    roots.dedup();
    let [root] = roots[..] else { return Err(UrdfError::Roots(roots.iter().map(|s| s.to_string()).collect())) };
    let start = match base {
        Some(b) if links.contains(&b) => b,
        Some(b) => return Err(UrdfError::NoSuchBase(b.into())),
        None => root,
    };

    // Does the subtree below joint `i` hold a moving joint? (URDF trees are finite and acyclic
    // once the root is unique; a depth bound guards against a malformed cycle anyway.)
    fn moves_below(i: usize, joints: &[Joint], children: &HashMap<&str, Vec<usize>>, depth: usize) -> bool {
        depth < joints.len() + 1
            && (is_moving(&joints[i].kind)
                || children
                    .get(joints[i].child.as_str())
                    .is_some_and(|c| c.iter().any(|&k| moves_below(k, joints, children, depth + 1))))
    }
    // The path of joints from the root.
    let path: Vec<usize> = match tip {
        Some(tip) => {
            let by_child: HashMap<&str, usize> =
                joints.iter().enumerate().map(|(i, j)| (j.child.as_str(), i)).collect();
            let mut path = vec![];
            let mut link = tip;
            while link != start {
                let &i = by_child.get(link).ok_or_else(|| match base {
                    Some(base) if link == root => UrdfError::TipNotBelowBase { tip: tip.into(), base: base.into() },
                    _ => UrdfError::NoSuchTip(tip.into()),
                })?;
                if path.len() > joints.len() {
                    return Err(UrdfError::NoSuchTip(tip.into()));
                }
                path.push(i);
                link = &joints[i].parent;
            }
            path.reverse();
            path
        }
        None => {
            let mut path = vec![];
            let mut link = start;
            while let Some(kids) = children.get(link) {
                let moving: Vec<usize> =
                    kids.iter().copied().filter(|&k| moves_below(k, &joints, &children, 0)).collect();
                let next = match moving[..] {
                    [one] => one,
                    [] if kids.len() == 1 => kids[0],
                    [] => break, // several fixed frames at the end: stop at this link
                    _ => {
                        return Err(UrdfError::Tree {
                            link: link.into(),
                            joints: moving.iter().map(|&k| joints[k].name.clone()).collect(),
                        })
                    }
                };
                if path.len() > joints.len() {
                    break;
                }
                path.push(next);
                link = &joints[next].child;
            }
            path
        }
    };

    let mut origins = Vec::new();
    let mut limits = Vec::new();
    let mut kinds = Vec::new();
    let mut names = Vec::new();
    let mut pending = Transform::identity();
    for &i in &path {
        let j = &joints[i];
        match j.kind.as_str() {
            "fixed" => pending = pending.then(&j.origin),
            "revolute" | "continuous" | "prismatic" => {
                let bad = |what: &str| UrdfError::BadJoint { joint: j.name.clone(), what: what.into() };
                let a = Vector::<3>::new(j.axis[0], j.axis[1], j.axis[2]);
                let norm = a.norm();
                if norm <= 1e-9 {
                    return Err(bad("zero <axis>"));
                }
                let align = align_z(&(a / norm));
                let lim = if j.kind == "continuous" {
                    let v = j.limit.map_or(f64::INFINITY, |l| l.2);
                    JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: v }
                } else {
                    let (lower, upper, velocity) =
                        j.limit.ok_or_else(|| bad(&format!("a {} joint needs <limit>", j.kind)))?;
                    if lower >= upper || velocity <= 0.0 {
                        return Err(bad(&format!(
                            "limit needs lower < upper and velocity > 0, got {lower}, {upper}, {velocity}"
                        )));
                    }
                    JointLimits { lower, upper, velocity }
                };
                origins.push(pending.then(&j.origin).then(&Transform { r: align, p: Vector::<3>::zeros() }));
                limits.push(lim);
                kinds.push(if j.kind == "prismatic" { JointKind::Prismatic } else { JointKind::Revolute });
                names.push(j.name.clone());
                pending = Transform { r: align.transpose(), p: Vector::<3>::zeros() };
            }
            other => return Err(UrdfError::Unsupported { joint: j.name.clone(), kind: other.into() }),
        }
    }
    Ok(SerialChain { origins, tool: pending, limits, kinds, names })
}
