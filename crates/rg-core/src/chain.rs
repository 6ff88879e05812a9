//! Spatial serial chains: `N` joints, each a fixed origin transform followed by a motion along
//! the joint frame's z axis (a rotation about it for a revolute joint, a translation along it for
//! a prismatic one, [`JointKind`]), then a tool transform. Forward kinematics (full pose) and the
//! geometric Jacobian (6×N, base frame, linear rows first) in one O(N) pass, no allocation.
//!
//! Units: a revolute joint's `q_i` is an angle in rad, a prismatic joint's a length in m; its
//! limits and rates follow (rad or m, rad/s or m/s, ...).
//!
//! Conventions (a revolute joint's angle `q_i` enters as `RotZ(q_i)` after the origin, a
//! prismatic joint's length as `TransZ(q_i)`):
//! * modified DH (Craig): `T_i = RotX(α_{i−1})·TransX(a_{i−1})·RotZ(q_i)·TransZ(d_i)`, so the
//!   origin is `RotX(α)·TransX(a)` and `TransZ(d)` follows the joint rotation — both commute with
//!   `RotZ`, so the origin is `RotX(α)·TransX(a)·TransZ(d)`.
//! * standard DH: `T_i = RotZ(q_i)·TransZ(d_i)·TransX(a_i)·RotX(α_i)`: the part after the joint
//!   rotation becomes the *next* joint's origin (and the last one's goes into the tool).
//!
//! Joint `i`'s axis in the base frame is the z axis of the frame right after its origin; the
//! Jacobian column is `[z_i × (p_e − o_i); z_i]` for a revolute joint and `[z_i; 0]` for a
//! prismatic one.
use crate::math::sin_cos;
use crate::sincos::sin_cos_lanes;
use crate::{Matrix, Vector};

/// A rigid transform: rotation `r` then translation `p` (`x ↦ r·x + p`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation.
    pub r: Matrix<3, 3>,
    /// Translation.
    pub p: Vector<3>,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self { r: Matrix::<3, 3>::identity(), p: Vector::<3>::zeros() }
    }

    /// `self · other`.
    #[inline]
    pub fn then(&self, other: &Transform) -> Transform {
        Transform { r: self.r * other.r, p: self.r * other.p + self.p }
    }

    /// Rotation about x by `a`.
    pub fn rot_x(a: f64) -> Self {
        let (s, c) = sin_cos(a);
        Self { r: Matrix::<3, 3>::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c), p: Vector::<3>::zeros() }
    }

    /// Rotation about z by `a`.
    pub fn rot_z(a: f64) -> Self {
        let (s, c) = sin_cos(a);
        Self { r: Matrix::<3, 3>::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), p: Vector::<3>::zeros() }
    }

    /// Translation by `(x, y, z)`.
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Self { r: Matrix::<3, 3>::identity(), p: Vector::<3>::new(x, y, z) }
    }

    /// URDF `origin`: translation `xyz`, rotation `rpy` (fixed axes X, then Y, then Z:
    /// `R = Rz(y)·Ry(p)·Rx(r)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let (sr, cr) = sin_cos(rpy[0]);
        let (sp, cp) = sin_cos(rpy[1]);
        let (sy, cy) = sin_cos(rpy[2]);
        let r = Matrix::<3, 3>::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        Self { r, p: Vector::<3>::new(xyz[0], xyz[1], xyz[2]) }
    }
}

/// Position and velocity limits of one joint, in its own unit ([`JointKind::unit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad (revolute) or m (prismatic).
    pub lower: f64,
    /// Upper position limit, rad or m.
    pub upper: f64,
    /// Velocity limit, rad/s or m/s.
    pub velocity: f64,
}

/// How a joint moves along its frame's z axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointKind {
    /// A rotation about z by `q` rad.
    #[default]
    Revolute,
    /// A translation along z by `q` m (a rail, a lift).
    Prismatic,
}

impl JointKind {
    /// The unit of the joint's position: `"rad"` or `"m"` (rates append `/s`, `/s²`, `/s³`).
    pub const fn unit(self) -> &'static str {
        match self {
            JointKind::Revolute => "rad",
            JointKind::Prismatic => "m",
        }
    }
}

/// The unit the joints of `kinds` share: `"rad"`, `"m"`, or `"rad or m"` for a mixed chain
/// (what a summary over all joints says).
pub fn common_unit(kinds: &[JointKind]) -> &'static str {
    match (kinds.contains(&JointKind::Revolute), kinds.contains(&JointKind::Prismatic)) {
        (true, true) => "rad or m",
        (false, true) => "m",
        _ => "rad",
    }
}

/// A serial chain of `N` joints, revolute or prismatic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain<const N: usize> {
    origins: [Origin; N],
    /// The end frame after the last joint, read like a joint's origin: a flange offset has no
    /// rotation to multiply by.
    tool: Origin,
    /// Joint limits.
    pub limits: [JointLimits; N],
    /// Each joint's kind (all revolute unless [`Chain::with_kinds`] says otherwise).
    kinds: [JointKind; N],
}

/// A joint origin, with the structure of its rotation read once at construction.
///
/// DH origins and most URDF ones rotate about x by 0 or ±π/2. Composing with such a rotation
/// is a relabelling of two columns (one negated), no arithmetic: that takes the 27
/// multiplications of a 3×3 product off each joint's step of the forward kinematics. Entries
/// within `1e-14` of 0 or ±1 count as exact (`cos(π/2)` evaluates to `6e-17`); the snapped
/// matrix is what the chain uses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Origin {
    t: Transform,
    kind: RotKind,
    /// `t`'s entries, each in both lanes.
    lanes: Lanes,
}

/// The rotation of an [`Origin`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RotKind {
    Identity,
    /// `RotX(π/2)`: columns `(x, y, z) ↦ (x, z, −y)`.
    XPlus,
    /// `RotX(−π/2)`: columns `(x, y, z) ↦ (x, −z, y)`.
    XMinus,
    General,
}

impl Origin {
    fn new(t: Transform) -> Self {
        let snap = |v: f64| {
            if v.abs() < 1e-14 {
                0.0
            } else if (v.abs() - 1.0).abs() < 1e-14 {
                v.signum()
            } else {
                v
            }
        };
        let r = t.r.map(snap);
        let id = Matrix::<3, 3>::identity();
        let x_plus = Matrix::<3, 3>::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
        let kind = if r == id {
            RotKind::Identity
        } else if r == x_plus {
            RotKind::XPlus
        } else if r == x_plus.transpose() {
            RotKind::XMinus
        } else {
            RotKind::General
        };
        // A general rotation is kept as given; the others as snapped.
        let t = if kind == RotKind::General { t } else { Transform { r, p: t.p } };
        Self { t, kind, lanes: Lanes::of(&t) }
    }
}

/// A 3-vector as the forward kinematics works on it: rows 0 and 1 side by side, row 2 alone.
///
/// Every operation is nalgebra's, row by row, in the same order (a matrix–vector product is
/// `((x·v₀ + y·v₁) + z·v₂)`, column by column), so a chain's frames are the same bits as with
/// nalgebra's 3×3 matrices (a test holds the matrix version as the oracle). The pair is what
/// the compiler keeps in one two-lane register: on an AMD Zen 3 a Panda pose took 13 % fewer
/// instructions and 10 % less time than with the matrices, the pose and Jacobian 9 % and 8 %.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pair3 {
    xy: [f64; 2],
    z: f64,
}

impl Pair3 {
    const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { xy: [x, y], z }
    }

    #[inline(always)]
    fn vector(self) -> Vector<3> {
        Vector::<3>::new(self.xy[0], self.xy[1], self.z)
    }

    /// `self · k`, `k` a scalar in both lanes.
    #[inline(always)]
    fn scaled(self, k: [f64; 2]) -> Self {
        Self { xy: [self.xy[0] * k[0], self.xy[1] * k[1]], z: self.z * k[0] }
    }

    #[inline(always)]
    fn plus(self, o: Self) -> Self {
        Self { xy: [self.xy[0] + o.xy[0], self.xy[1] + o.xy[1]], z: self.z + o.z }
    }

    #[inline(always)]
    fn minus(self, o: Self) -> Self {
        Self { xy: [self.xy[0] - o.xy[0], self.xy[1] - o.xy[1]], z: self.z - o.z }
    }

    #[inline(always)]
    fn neg(self) -> Self {
        Self { xy: [-self.xy[0], -self.xy[1]], z: -self.z }
    }
}

/// A transform's entries, each in both lanes, read once: `p[i]` is `(p_i, p_i)`, `r[k][i]` is
/// `(r_ik, r_ik)` (column `k`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lanes {
    p: [[f64; 2]; 3],
    r: [[[f64; 2]; 3]; 3],
}

impl Lanes {
    fn of(t: &Transform) -> Self {
        Self {
            p: core::array::from_fn(|i| [t.p[i]; 2]),
            r: core::array::from_fn(|k| core::array::from_fn(|i| [t.r[(i, k)]; 2])),
        }
    }
}

/// A frame in the forward kinematics' layout: the rotation's columns and the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    x: Pair3,
    y: Pair3,
    z: Pair3,
    p: Pair3,
}

impl Frame {
    const IDENTITY: Frame = Frame {
        x: Pair3::new(1.0, 0.0, 0.0),
        y: Pair3::new(0.0, 1.0, 0.0),
        z: Pair3::new(0.0, 0.0, 1.0),
        p: Pair3::new(0.0, 0.0, 0.0),
    };

    /// `R · v + p` for `v` given in both lanes: nalgebra's `r * v + p`.
    #[inline(always)]
    fn apply(&self, v: &[[f64; 2]; 3]) -> Pair3 {
        self.rotate(v).plus(self.p)
    }

    /// `R · v` for `v` given in both lanes: nalgebra's `r * v`.
    #[inline(always)]
    fn rotate(&self, v: &[[f64; 2]; 3]) -> Pair3 {
        self.x.scaled(v[0]).plus(self.y.scaled(v[1])).plus(self.z.scaled(v[2]))
    }

    /// `self · t` for a general transform ([`Transform::then`]).
    #[inline(always)]
    fn then(&self, t: &Lanes) -> Frame {
        Frame { x: self.rotate(&t.r[0]), y: self.rotate(&t.r[1]), z: self.rotate(&t.r[2]), p: self.apply(&t.p) }
    }

    /// `self · origin`: a relabelling of columns for the rotations about x by 0 or ±π/2.
    #[inline(always)]
    fn then_origin(&self, origin: &Origin) -> Frame {
        let p = self.apply(&origin.lanes.p);
        let (x, y, z) = match origin.kind {
            RotKind::Identity => (self.x, self.y, self.z),
            RotKind::XPlus => (self.x, self.z, self.y.neg()),
            RotKind::XMinus => (self.x, self.z.neg(), self.y),
            RotKind::General => return self.then(&origin.lanes),
        };
        Frame { x, y, z, p }
    }

    /// `self · RotZ(θ)` given `(sin θ, cos θ)`: only the first two columns change (12
    /// multiplications instead of a full product's 36).
    #[inline(always)]
    fn then_rot_z(&self, s: f64, c: f64) -> Frame {
        let (s, c) = ([s; 2], [c; 2]);
        Frame { x: self.x.scaled(c).plus(self.y.scaled(s)), y: self.y.scaled(c).minus(self.x.scaled(s)), ..*self }
    }

    /// `self · TransZ(d)`: only the origin moves, along the z column.
    #[inline(always)]
    fn then_trans_z(&self, d: f64) -> Frame {
        Frame { p: self.p.plus(self.z.scaled([d; 2])), ..*self }
    }

    /// `self` after joint `kind`'s motion by `q` (`(s, c)` its sine and cosine, used if revolute).
    #[inline(always)]
    fn then_joint(&self, kind: JointKind, q: f64, s: f64, c: f64) -> Frame {
        match kind {
            JointKind::Revolute => self.then_rot_z(s, c),
            JointKind::Prismatic => self.then_trans_z(q),
        }
    }

    #[inline(always)]
    fn transform(&self) -> Transform {
        Transform {
            r: Matrix::<3, 3>::from_columns(&[self.x.vector(), self.y.vector(), self.z.vector()]),
            p: self.p.vector(),
        }
    }
}

/// The end frame's pose and the geometric Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics6<const N: usize> {
    /// End frame in the base frame.
    pub pose: Transform,
    /// `6×N`: rows 0–2 linear velocity of the end-frame origin, rows 3–5 angular velocity,
    /// both in the base frame.
    pub jacobian: Matrix<6, N>,
}

/// Joint axes and origins along a chain (base frame), with the end pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames<const N: usize> {
    /// Joint `i`'s axis (unit).
    pub z: [Vector<3>; N],
    /// A point on joint `i`'s axis: the origin of its frame (before the joint's own motion).
    pub o: [Vector<3>; N],
    /// The end frame.
    pub pose: Transform,
    /// Each joint's kind, as the chain gave them.
    pub kinds: [JointKind; N],
}

/// Every axis and origin zero, the end frame the identity: the value a [`Kinematics::Data`]
/// starts from before its first forward kinematics.
///
/// [`Kinematics::Data`]: crate::kinematics::Kinematics::Data
impl<const N: usize> Default for Frames<N> {
    fn default() -> Self {
        Self {
            z: [Vector::<3>::zeros(); N],
            o: [Vector::<3>::zeros(); N],
            pose: Transform::identity(),
            kinds: [JointKind::Revolute; N],
        }
    }
}

impl<const N: usize> Frames<N> {
    /// The velocity of a point `x` carried by the links after joint `i`, per unit of `q̇_i`:
    /// `z_i × (x − o_i)` for a revolute joint, `z_i` for a prismatic one.
    #[inline(always)]
    pub fn point_velocity(&self, i: usize, x: &Vector<3>) -> Vector<3> {
        match self.kinds[i] {
            JointKind::Revolute => self.z[i].cross(&(x - self.o[i])),
            JointKind::Prismatic => self.z[i],
        }
    }

    /// The geometric Jacobian of these frames: column `i` is `[z_i × (p_e − o_i); z_i]` for a
    /// revolute joint, `[z_i; 0]` for a prismatic one.
    #[inline]
    pub fn jacobian(&self) -> Matrix<6, N> {
        let mut jacobian = Matrix::<6, N>::zeros();
        for i in 0..N {
            let lin = self.point_velocity(i, &self.pose.p);
            let turns = f64::from(u8::from(self.kinds[i] == JointKind::Revolute));
            for k in 0..3 {
                jacobian[(k, i)] = lin[k];
                jacobian[(k + 3, i)] = self.z[i][k] * turns;
            }
        }
        jacobian
    }
}

impl<const N: usize> Chain<N> {
    /// A chain from its joint origins (joint `i`'s frame relative to the previous joint's frame
    /// after that joint's rotation; the first relative to the base), the tool (end frame
    /// relative to the last joint's frame after its rotation) and the limits.
    /// Every joint is revolute; [`Chain::with_kinds`] makes some prismatic.
    pub fn new(origins: [Transform; N], tool: Transform, limits: [JointLimits; N]) -> Self {
        Self { origins: origins.map(Origin::new), tool: Origin::new(tool), limits, kinds: [JointKind::Revolute; N] }
    }

    /// The same chain with each joint's kind from `kinds` (the limits are read in its unit).
    pub fn with_kinds(self, kinds: [JointKind; N]) -> Self {
        Self { kinds, ..self }
    }

    /// Each joint's kind.
    pub fn kinds(&self) -> &[JointKind; N] {
        &self.kinds
    }

    /// Joint `i`'s origin, as [`Chain::new`] took it (rounding noise snapped, see `Origin`).
    pub fn origin(&self, i: usize) -> Option<&Transform> {
        self.origins.get(i).map(|o| &o.t)
    }

    /// The tool transform.
    pub fn tool(&self) -> &Transform {
        &self.tool.t
    }

    /// From modified (Craig) DH parameters `a_{i−1}`, `d_i`, `α_{i−1}`.
    pub fn from_modified_dh(
        a: [f64; N],
        d: [f64; N],
        alpha: [f64; N],
        tool: Transform,
        limits: [JointLimits; N],
    ) -> Self {
        let origins = core::array::from_fn(|i| {
            Transform::rot_x(alpha[i])
                .then(&Transform::translation(a[i], 0.0, 0.0))
                .then(&Transform::translation(0.0, 0.0, d[i]))
        });
        Self::new(origins, tool, limits)
    }

    /// From standard DH parameters `a_i`, `d_i`, `α_i`; `tool` follows frame N.
    pub fn from_standard_dh(
        a: [f64; N],
        d: [f64; N],
        alpha: [f64; N],
        tool: Transform,
        limits: [JointLimits; N],
    ) -> Self {
        // The part after joint i's rotation: TransZ(d_i)·TransX(a_i)·RotX(α_i).
        let after = |i: usize| {
            Transform::translation(0.0, 0.0, d[i])
                .then(&Transform::translation(a[i], 0.0, 0.0))
                .then(&Transform::rot_x(alpha[i]))
        };
        let origins = core::array::from_fn(|i| if i == 0 { Transform::identity() } else { after(i - 1) });
        Self::new(origins, after(N - 1).then(&tool), limits)
    }

    /// Each joint's axis `z_i` and origin `o_i` in the base frame, and the end pose, at `q`.
    #[inline]
    pub fn frames(&self, q: &Vector<N>) -> Frames<N> {
        let mut frames = Frames::default();
        self.frames_into(q, &mut frames);
        frames
    }

    /// [`Chain::frames`] written into `frames` in place (a step's data,
    /// [`crate::kinematics::Kinematics::forward`]).
    #[inline]
    pub fn frames_into(&self, q: &Vector<N>, frames: &mut Frames<N>) {
        let mut t = Frame::IDENTITY;
        let (s, c) = sin_cos_lanes(&q.data.0[0]);
        for i in 0..N {
            t = t.then_origin(&self.origins[i]);
            frames.z[i] = t.z.vector();
            frames.o[i] = t.p.vector();
            t = t.then_joint(self.kinds[i], q[i], s[i], c[i]);
        }
        frames.pose = t.then_origin(&self.tool).transform();
        frames.kinds = self.kinds;
    }

    /// Pose of the end frame and the geometric Jacobian at `q`, in one pass.
    #[inline]
    pub fn kinematics(&self, q: &Vector<N>) -> Kinematics6<N> {
        let frames = self.frames(q);
        Kinematics6 { pose: frames.pose, jacobian: frames.jacobian() }
    }

    /// The reach of the end frame's origin, ignoring joint limits (a sphere; an outer bound).
    ///
    /// The distance between consecutive joint origins is fixed (a rigid offset in the previous
    /// joint's frame) but for a prismatic joint's travel, so `|p − o_1| ≤ Σ_{i>1} |t_i| +
    /// |t_tool| + Σ_prismatic max(|lower|, |upper|)` by the triangle inequality. The
    /// centre is the *shoulder*: the second joint's origin when it lies on the first joint's axis
    /// (then no joint moves it: the Panda's and the iiwa's at 0.333 m and 0.36 m), else the
    /// first joint's origin.
    pub fn reach(&self) -> crate::kinematics::Reach {
        let mut centre = self.origins.first().map_or(Vector::<3>::zeros(), |o| o.t.p);
        let mut first = 1;
        if N > 1 {
            let t1 = self.origins[1].t.p;
            if t1[0].abs() < 1e-12 && t1[1].abs() < 1e-12 {
                centre += self.origins[0].t.r.column(2) * t1[2];
                first = 2;
            }
        }
        let links: f64 = self.origins.iter().skip(first).map(|o| o.t.p.norm()).sum();
        // A prismatic joint lengthens the offset after it by at most its travel.
        let travel: f64 = (0..N)
            .filter(|&i| self.kinds[i] == JointKind::Prismatic)
            .map(|i| self.limits[i].lower.abs().max(self.limits[i].upper.abs()))
            .sum();
        crate::kinematics::Reach {
            centre: [centre[0], centre[1], centre[2]],
            r_min: 0.0,
            r_max: links + travel + self.tool.t.p.norm(),
        }
    }

    /// Pose of the end frame only.
    #[inline]
    pub fn pose(&self, q: &Vector<N>) -> Transform {
        let mut t = Frame::IDENTITY;
        let (s, c) = sin_cos_lanes(&q.data.0[0]);
        for i in 0..N {
            t = t.then_origin(&self.origins[i]).then_joint(self.kinds[i], q[i], s[i], c[i]);
        }
        t.then_origin(&self.tool).transform()
    }
}

const fn lim(deg_lo: f64, deg_hi: f64, vel_deg: f64) -> JointLimits {
    const D: f64 = core::f64::consts::PI / 180.0;
    JointLimits { lower: deg_lo * D, upper: deg_hi * D, velocity: vel_deg * D }
}

/// Franka Emika Panda, modified DH (Craig), end frame = flange (`TransZ(0.107)` after joint 7),
/// no hand. Joint and velocity limits from Franka's datasheet (rad: ±2.8973, −1.7628…1.7628,
/// ±2.8973, −3.0718…−0.0698, ±2.8973, −0.0175…3.7525, ±2.8973; rad/s 2.175 ×4, 2.61 ×3).
pub fn panda() -> Chain<7> {
    use core::f64::consts::FRAC_PI_2 as H;
    let r = |lo: f64, hi: f64, v: f64| JointLimits { lower: lo, upper: hi, velocity: v };
    Chain::from_modified_dh(
        [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088],
        [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0],
        [0.0, -H, H, H, -H, H, H],
        Transform::translation(0.0, 0.0, 0.107),
        [
            r(-2.8973, 2.8973, 2.175),
            r(-1.7628, 1.7628, 2.175),
            r(-2.8973, 2.8973, 2.175),
            r(-3.0718, -0.0698, 2.175),
            r(-2.8973, 2.8973, 2.61),
            r(-0.0175, 3.7525, 2.61),
            r(-2.8973, 2.8973, 2.61),
        ],
    )
}

/// KUKA LBR iiwa 14 R820, standard DH, end frame = frame 7, no tool. Limits from KUKA's
/// datasheet: ±170°, ±120°, ±170°, ±120°, ±170°, ±120°, ±175°; 85, 85, 100, 75, 130, 135,
/// 135 °/s.
pub fn iiwa14() -> Chain<7> {
    use core::f64::consts::FRAC_PI_2 as H;
    Chain::from_standard_dh(
        [0.0; 7],
        [0.36, 0.0, 0.42, 0.0, 0.4, 0.0, 0.126],
        [-H, H, H, -H, -H, H, 0.0],
        Transform::identity(),
        [
            lim(-170.0, 170.0, 85.0),
            lim(-120.0, 120.0, 85.0),
            lim(-170.0, 170.0, 100.0),
            lim(-120.0, 120.0, 75.0),
            lim(-170.0, 170.0, 130.0),
            lim(-120.0, 120.0, 135.0),
            lim(-175.0, 175.0, 135.0),
        ],
    )
}

/// Universal Robots UR5e, Universal Robots' published standard DH parameters (a = 0, −0.425,
/// −0.3922, 0, 0, 0 m; d = 0.1625, 0, 0, 0.1333, 0.0997, 0.0996 m; α = π/2, 0, 0, π/2, −π/2, 0),
/// end frame = the tool flange (frame 6), no tool. Every joint ±2π rad and π rad/s (180 °/s), as
/// Universal Robots' data sheet gives them.
pub fn ur5e() -> Chain<6> {
    use core::f64::consts::{FRAC_PI_2 as H, PI, TAU};
    let j = JointLimits { lower: -TAU, upper: TAU, velocity: PI };
    Chain::from_standard_dh(
        [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0],
        [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996],
        [H, 0.0, 0.0, H, -H, 0.0],
        Transform::identity(),
        [j; 6],
    )
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn q_samples() -> [Vector<7>; 4] {
        [
            Vector::<7>::zeros(),
            Vector::<7>::from_column_slice(&[0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]),
            Vector::<7>::from_column_slice(&[-1.2, 0.8, -0.5, -0.9, 1.9, 0.3, -2.0]),
            Vector::<7>::from_column_slice(&[2.5, -1.5, 2.0, -2.8, -2.5, 3.5, 2.8]),
        ]
    }

    #[test]
    fn home_poses_are_the_datasheet_ones() {
        let p = panda().pose(&Vector::<7>::zeros());
        assert!((p.p - Vector::<3>::new(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107)).norm() < 1e-12, "{:?}", p.p);
        let i = iiwa14().pose(&Vector::<7>::zeros());
        assert!((i.p - Vector::<3>::new(0.0, 0.0, 0.36 + 0.42 + 0.4 + 0.126)).norm() < 1e-12, "{:?}", i.p);
        // The UR5e's flange at zero: x = a2 + a3, y = −(d4 + d6), z = d1 − d5, pointing down −y.
        let u = ur5e().pose(&Vector::<6>::zeros());
        let expected = Vector::<3>::new(-0.425 - 0.3922, -0.1333 - 0.0996, 0.1625 - 0.0997);
        assert!((u.p - expected).norm() < 1e-12, "{:?}", u.p);
        assert!((u.r.column(2) - Vector::<3>::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{:?}", u.r);
    }

    /// The Panda's flange at the benches' posture (`benches/cases::ARM_Q`), to the 12 digits the
    /// `benches/README.md` quotes for KDL's and Pinocchio's models of the same arm and ours
    /// (`benches/panda_dh.hpp`).
    #[test]
    fn the_panda_pose_at_the_benches_posture_is_the_one_kdl_gives() {
        let p = panda().pose(&q_samples()[1]).p;
        let kdl = Vector::<3>::new(0.367688184830, 0.215304554253, 0.695519269181);
        assert!((p - kdl).amax() <= 5e-13, "{p:?}");
    }

    /// The Jacobian at `q` against central differences of the pose: linear rows from the
    /// position, angular rows from `vee(dR · Rᵀ)`.
    fn assert_jacobian_matches_finite_differences<const N: usize>(chain: &Chain<N>, q: &Vector<N>) {
        let k = chain.kinematics(q);
        assert!((k.pose.p - chain.pose(q).p).norm() < 1e-14);
        let h = 1e-6;
        for j in 0..N {
            let (mut qp, mut qm) = (*q, *q);
            qp[j] += h;
            qm[j] -= h;
            let (tp, tm) = (chain.pose(&qp), chain.pose(&qm));
            let dp = (tp.p - tm.p) / (2.0 * h);
            let dr = (tp.r - tm.r) / (2.0 * h) * k.pose.r.transpose();
            let w = Vector::<3>::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            for r in 0..3 {
                assert!((k.jacobian[(r, j)] - dp[r]).abs() < 1e-7, "linear ({r}, {j}) at {q:?}");
                assert!((k.jacobian[(r + 3, j)] - w[r]).abs() < 1e-7, "angular ({r}, {j}) at {q:?}");
            }
        }
    }

    #[test]
    fn the_jacobian_matches_finite_differences() {
        for chain in [panda(), iiwa14()] {
            for q in q_samples() {
                assert_jacobian_matches_finite_differences(&chain, &q);
            }
        }
    }

    /// The forward kinematics as it was written with nalgebra's matrices (relabelled columns
    /// for the rotations about x by 0 or ±π/2, full products otherwise): the working layout
    /// must give its bits exactly, frames and pose, for DH chains and for general origins.
    #[test]
    fn the_working_layout_gives_the_matrix_forward_kinematics_bit_for_bit() {
        fn then_origin(t: &Transform, origin: &Origin) -> Transform {
            let (x, y, zc) = (t.r.column(0).into_owned(), t.r.column(1).into_owned(), t.r.column(2).into_owned());
            let p = t.r * origin.t.p + t.p;
            match origin.kind {
                RotKind::Identity => Transform { r: t.r, p },
                RotKind::XPlus => Transform { r: Matrix::<3, 3>::from_columns(&[x, zc, -y]), p },
                RotKind::XMinus => Transform { r: Matrix::<3, 3>::from_columns(&[x, -zc, y]), p },
                RotKind::General => t.then(&origin.t),
            }
        }
        fn reference<const N: usize>(chain: &Chain<N>, q: &Vector<N>) -> Frames<N> {
            let (mut z, mut o) = ([Vector::<3>::zeros(); N], [Vector::<3>::zeros(); N]);
            let mut t = Transform::identity();
            for i in 0..N {
                t = then_origin(&t, &chain.origins[i]);
                z[i] = t.r.column(2).into_owned();
                o[i] = t.p;
                let (s, c) = sin_cos_lanes(&[q[i]]);
                let (x, y) = (t.r.column(0).into_owned(), t.r.column(1).into_owned());
                t.r.set_column(0, &(x * c[0] + y * s[0]));
                t.r.set_column(1, &(y * c[0] - x * s[0]));
            }
            Frames { z, o, pose: then_origin(&t, &chain.tool), kinds: chain.kinds }
        }
        let general = Chain::new(
            core::array::from_fn(|i| {
                Transform::from_xyz_rpy([0.1 * i as f64, -0.05, 0.2], [0.3, -0.2 * i as f64, 0.7])
            }),
            Transform::from_xyz_rpy([0.0, 0.02, 0.1], [0.1, 0.2, -0.3]),
            panda().limits,
        );
        let mut samples = q_samples().to_vec();
        samples.extend((0..200).map(|k| Vector::<7>::from_fn(|i, _| ((k * 7 + i * 3) as f64 * 0.37).sin() * 2.9)));
        for chain in [panda(), iiwa14(), general] {
            for q in &samples {
                let (got, want) = (chain.frames(q), reference(&chain, q));
                let bits = |f: &Frames<7>| {
                    f.z.iter()
                        .chain(f.o.iter())
                        .flat_map(|v| v.iter().copied())
                        .chain(f.pose.r.iter().copied())
                        .chain(f.pose.p.iter().copied())
                        .map(f64::to_bits)
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&got), bits(&want), "frames at {q:?}");
                let (pose, want) = (chain.pose(q), want.pose);
                assert_eq!(
                    (pose.r.map(f64::to_bits), pose.p.map(f64::to_bits)),
                    (want.r.map(f64::to_bits), want.p.map(f64::to_bits))
                );
            }
        }
    }

    /// The Panda on a rail along the base's x axis (±0.6 m, 1 m/s), for the tests of prismatic
    /// joints.
    pub(crate) fn panda_on_rail() -> Chain<8> {
        use core::f64::consts::FRAC_PI_2 as H;
        let panda = panda();
        let to_x = Transform::from_xyz_rpy([0.0; 3], [0.0, H, 0.0]);
        let back = Transform::from_xyz_rpy([0.0; 3], [0.0, -H, 0.0]);
        let mut origins = [Transform::identity(); 8];
        origins[0] = to_x;
        for (i, o) in origins.iter_mut().enumerate().skip(1) {
            *o = *panda.origin(i - 1).expect("7 origins");
        }
        origins[1] = back.then(&origins[1]);
        let mut limits = [JointLimits { lower: -0.6, upper: 0.6, velocity: 1.0 }; 8];
        limits[1..].copy_from_slice(&panda.limits);
        let mut kinds = [JointKind::Revolute; 8];
        kinds[0] = JointKind::Prismatic;
        Chain::new(origins, *panda.tool(), limits).with_kinds(kinds)
    }

    /// The rail's joint carries the whole Panda along x by `q_0`; the Jacobian's rail column is
    /// `[x; 0]` and every column matches finite differences; the reach grows by the travel.
    #[test]
    fn a_prismatic_joint_translates_along_its_axis() {
        let (rail, panda) = (panda_on_rail(), panda());
        for (k, q7) in q_samples().iter().enumerate() {
            let d = [-0.6, -0.1, 0.25, 0.6][k];
            let q = Vector::<8>::from_fn(|i, _| if i == 0 { d } else { q7[i - 1] });
            let (got, want) = (rail.pose(&q), panda.pose(q7));
            assert!((got.p - want.p - Vector::<3>::new(d, 0.0, 0.0)).amax() < 1e-15, "{:?}", got.p);
            assert!((got.r - want.r).amax() < 1e-15);
            let k8 = rail.kinematics(&q);
            assert!((k8.pose.p - got.p).amax() < 1e-15);
            let column = k8.jacobian.column(0).into_owned();
            assert!((column - crate::Vector::<6>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)).amax() < 1e-15, "{column:?}");
            // The arm's columns are the Panda's own at the same posture.
            let j7 = panda.kinematics(q7).jacobian;
            assert!((k8.jacobian.fixed_columns::<7>(1) - j7).amax() < 1e-14);
            assert_jacobian_matches_finite_differences(&rail, &q);
        }
        assert_eq!(rail.kinds()[0], JointKind::Prismatic);
        assert_eq!(JointKind::Prismatic.unit(), "m");
        // The travel is counted, and the sphere holds every pose of the rail's range.
        let turning = rail.with_kinds([JointKind::Revolute; 8]);
        assert!((rail.reach().r_max - turning.reach().r_max - 0.6).abs() < 1e-12);
        let reach = rail.reach();
        let centre = Vector::<3>::from(reach.centre);
        for k in 0..200 {
            let q = Vector::<8>::from_fn(|i, _| {
                let l = rail.limits[i];
                l.lower + (l.upper - l.lower) * (0.5 + 0.5 * ((k * 8 + i * 5) as f64 * 0.77).sin())
            });
            assert!((rail.pose(&q).p - centre).norm() <= reach.r_max, "{q:?}");
        }
    }

    #[test]
    fn rpy_matches_fixed_axis_composition() {
        let (r, p, y) = (0.3, -0.7, 1.1);
        let t = Transform::from_xyz_rpy([1.0, 2.0, 3.0], [r, p, y]);
        let (sp, cp) = sin_cos(p);
        let ry = Matrix::<3, 3>::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let expected = Transform::rot_z(y).r * ry * Transform::rot_x(r).r;
        assert!((t.r - expected).norm() < 1e-15);
        assert_eq!(t.p, Vector::<3>::new(1.0, 2.0, 3.0));
    }
}
