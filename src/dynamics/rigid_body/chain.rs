//! A serial chain of N revolute or prismatic joints and its dynamics algorithms.
//!
//! Every algorithm runs in the world (base) frame: a forward pass places each body and its
//! joint axis `S_i` in the base frame, so that the recursions are sums of spatial vectors
//! with no per-joint frame change (Featherstone 2008, §4 and §7, in "ground" coordinates).

use nalgebra::{Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::spatial::{Force, Inertia, Motion, Se3, rotation_matrix};
use crate::dynamics::{DynamicsTerms, Manipulator};

/// How a joint moves its child body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis.
    Revolute,
    /// Translation by `q` (m) along the axis.
    Prismatic,
}

/// One joint and the body it carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// Pose of the joint frame (at `q = 0`) in the previous body's frame (the base frame
    /// for the first joint).
    pub placement: Se3,
    pub kind: JointKind,
    /// Unit joint axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Inertia of the body carried by the joint, in the joint frame (after the joint motion).
    pub inertia: Inertia,
    /// Reflected rotor inertia `G² J_m` added to `M_ii`, kg·m² (kg for a prismatic joint).
    pub armature: f64,
    /// Viscous friction coefficient, N·m·s/rad (N·s/m).
    pub viscous: f64,
    /// Coulomb friction torque, N·m (N).
    pub coulomb: f64,
    /// Largest torque (force) the drive delivers, N·m (N); `f64::INFINITY` for none.
    pub effort_limit: f64,
}

/// A serial chain of N joints: the model, parsed once; the algorithms keep their per-call
/// scratch on the stack ([`Workspace`]), so nothing allocates per call.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain<const N: usize> {
    pub links: [Link; N],
    /// Gravitational acceleration in the base frame, m/s² (e.g. `(0, 0, −9.81)`).
    pub gravity: Vector3<f64>,
}

/// Per-call scratch of the algorithms: the world-frame kinematics of each body.
#[derive(Clone, Copy, Debug)]
pub struct Workspace<const N: usize> {
    /// Pose of each joint frame (after the joint motion) in the base frame.
    pub pose: [Se3; N],
    /// Joint axis `S_i` in the base frame.
    pub s: [Motion; N],
    /// Body velocity `v_i` in the base frame.
    pub v: [Motion; N],
    /// Body inertia in the base frame.
    pub inertia: [Inertia; N],
    /// Composite inertia of bodies `i..N` in the base frame.
    pub composite: [Inertia; N],
}

impl<const N: usize> Default for Workspace<N> {
    fn default() -> Self {
        Self {
            pose: [Se3::IDENTITY; N],
            s: [Motion::ZERO; N],
            v: [Motion::ZERO; N],
            inertia: [Inertia::ZERO; N],
            composite: [Inertia::ZERO; N],
        }
    }
}

impl<const N: usize> Chain<N> {
    pub fn new(links: [Link; N], gravity: Vector3<f64>) -> Self {
        Self { links, gravity }
    }

    /// Spatial acceleration of the base that stands in for gravity: `a_0 = (0, −g)`.
    #[inline]
    fn base_acceleration(&self) -> Motion {
        Motion::new(Vector3::zeros(), -self.gravity)
    }

    /// Forward kinematics: poses, axes and inertias in the base frame.
    pub fn kinematics(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>) {
        let mut parent = Se3::IDENTITY;
        for (i, l) in self.links.iter().enumerate() {
            let mut pose = parent.compose(&l.placement);
            let z_axis = l.axis == Vector3::z();
            match l.kind {
                // A rotation about the frame's z axis (every DH joint) mixes two columns.
                JointKind::Revolute if z_axis => {
                    let (s, c) = q[i].sin_cos();
                    let (c0, c1) = (
                        pose.rot.column(0).into_owned(),
                        pose.rot.column(1).into_owned(),
                    );
                    pose.rot.set_column(0, &(c0 * c + c1 * s));
                    pose.rot.set_column(1, &(c1 * c - c0 * s));
                }
                JointKind::Revolute => pose.rot *= rotation_matrix(&l.axis, q[i]),
                JointKind::Prismatic => pose.trans += pose.rot * (l.axis * q[i]),
            }
            let a = if z_axis {
                pose.rot.column(2).into_owned()
            } else {
                pose.rot * l.axis
            };
            ws.s[i] = match l.kind {
                JointKind::Revolute => Motion::new(a, pose.trans.cross(&a)),
                JointKind::Prismatic => Motion::new(Vector3::zeros(), a),
            };
            ws.inertia[i] = l.inertia.transformed(&pose);
            ws.pose[i] = pose;
            parent = pose;
        }
    }

    /// Velocities `v_i = v_{i−1} + S_i q̇_i` (after [`Chain::kinematics`]).
    fn velocities(&self, ws: &mut Workspace<N>, dq: &SVector<f64, N>) {
        let mut v = Motion::ZERO;
        for i in 0..N {
            v += ws.s[i] * dq[i];
            ws.v[i] = v;
        }
    }

    /// Composite inertias `I^c_i = Σ_{k ≥ i} I_k` (after [`Chain::kinematics`]).
    fn composites(&self, ws: &mut Workspace<N>) {
        let mut c = Inertia::ZERO;
        for i in (0..N).rev() {
            c += ws.inertia[i];
            ws.composite[i] = c;
        }
    }

    /// Recursive Newton–Euler: `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)`, armature included, friction
    /// not (see [`Chain::friction_torque`]).
    pub fn rnea(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.kinematics(ws, q);
        self.rnea_after_kinematics(ws, dq, ddq)
    }

    /// The recursions of [`Chain::rnea`] on kinematics already in `ws`.
    fn rnea_after_kinematics(
        &self,
        ws: &Workspace<N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let mut f = [Force::ZERO; N];
        let mut v = Motion::ZERO;
        let mut a = self.base_acceleration();
        for i in 0..N {
            let sdq = ws.s[i] * dq[i];
            v += sdq;
            // a_i = a_{i−1} + S_i q̈_i + v_i × S_i q̇_i.
            a += ws.s[i] * ddq[i] + v.cross_motion(&sdq);
            let h = ws.inertia[i].apply(&v);
            f[i] = ws.inertia[i].apply(&a) + v.cross_force(&h);
        }
        let mut tau = SVector::<f64, N>::zeros();
        let mut acc = Force::ZERO;
        for i in (0..N).rev() {
            acc += f[i];
            tau[i] = ws.s[i].dot(&acc) + self.links[i].armature * ddq[i];
        }
        tau
    }

    /// Composite-rigid-body algorithm: `M_ij = S_i · (I^c_j S_j)` for `i ≤ j`, plus the
    /// armature on the diagonal (after [`Chain::kinematics`] and the composites).
    fn crba_from_composites(&self, ws: &Workspace<N>) -> SMatrix<f64, N, N> {
        let mut m = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            let f = ws.composite[j].apply(&ws.s[j]);
            for i in 0..j {
                let mij = ws.s[i].dot(&f);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
            m[(j, j)] = ws.s[j].dot(&f) + self.links[j].armature;
        }
        m
    }

    /// The mass matrix `M(q)` as [`Chain::terms_with`] and `mass_and_bias` form it, bit for
    /// bit: on [`Chain::kinematics`] and the composites, which it leaves in `ws`.
    /// [`Chain::crba`] is the same to rounding, and faster; the plant takes this one, so that
    /// its energy and stop damping agree exactly with the `M` of the other algorithms.
    pub fn crba_world(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.kinematics(ws, q);
        self.composites(ws);
        self.crba_from_composites(ws)
    }

    /// `G_i = S_i · (I^c_i a_0)`, the torque that holds the arm against gravity (after the
    /// composites).
    fn gravity_from_composites(&self, ws: &Workspace<N>) -> SVector<f64, N> {
        let a0 = self.base_acceleration();
        SVector::<f64, N>::from_fn(|i, _| ws.s[i].dot(&ws.composite[i].apply(&a0)))
    }

    /// Gravity torque `G(q)`.
    pub fn gravity_torque(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.kinematics(ws, q);
        self.composites(ws);
        self.gravity_from_composites(ws)
    }

    /// The Christoffel-consistent Coriolis matrix (after kinematics, velocities, composites):
    /// `C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)` with the body matrix
    /// `B(I, v) = ½ [(v×*) I − I (v×) + (I v)×̄*]`, so that `C q̇` is the Coriolis and
    /// centrifugal torque and `Ṁ = C + Cᵀ` (Echeandia & Wensing 2021). For a chain, with
    /// `Ṡ_j = v_j × S_j` and the composites `I^c`, `B^c` of bodies `k ≥ i`:
    /// `C_ij = S_i · (I^c_j Ṡ_j + B^c_j S_j)` for `i ≤ j`, and
    /// `C_ij = (I^c_i S_i) · Ṡ_j + (B^cᵀ_i S_i) · S_j` for `i > j`.
    fn coriolis_from_velocities(&self, ws: &Workspace<N>) -> SMatrix<f64, N, N> {
        let mut b = [Matrix6::<f64>::zeros(); N];
        let mut acc = Matrix6::<f64>::zeros();
        for k in (0..N).rev() {
            let v = &ws.v[k];
            let i6 = ws.inertia[k].matrix();
            let iv = ws.inertia[k].apply(v);
            acc += 0.5
                * (v.cross_force_matrix() * i6 - i6 * v.cross_motion_matrix()
                    + iv.cross_bar_matrix());
            b[k] = acc;
        }
        let s: [Vector6<f64>; N] = core::array::from_fn(|i| ws.s[i].to_vector());
        let sdot: [Vector6<f64>; N] =
            core::array::from_fn(|j| ws.v[j].cross_motion(&ws.s[j]).to_vector());
        let mut c = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            // Column j above and on the diagonal.
            let f = ws.composite[j]
                .apply(&Motion::from_vector(&sdot[j]))
                .to_vector()
                + b[j] * s[j];
            for i in 0..=j {
                c[(i, j)] = s[i].dot(&f);
            }
        }
        for i in 0..N {
            // Row i left of the diagonal.
            let a = ws.composite[i].apply(&ws.s[i]).to_vector();
            let bt = b[i].transpose() * s[i];
            for j in 0..i {
                c[(i, j)] = a.dot(&sdot[j]) + bt.dot(&s[j]);
            }
        }
        c
    }

    /// The Coriolis matrix `C(q, q̇)` with `Ṁ − 2C` skew-symmetric.
    pub fn coriolis_matrix(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> SMatrix<f64, N, N> {
        self.kinematics(ws, q);
        self.velocities(ws, dq);
        self.composites(ws);
        self.coriolis_from_velocities(ws)
    }

    /// M, C and G from one forward pass.
    pub fn terms_with(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> DynamicsTerms<N> {
        self.kinematics(ws, q);
        self.velocities(ws, dq);
        self.composites(ws);
        DynamicsTerms {
            m: self.crba_from_composites(ws),
            c: self.coriolis_from_velocities(ws),
            g: self.gravity_from_composites(ws),
        }
    }

    /// Articulated-body algorithm: `q̈` from `τ` (armature included, friction not: pass
    /// `τ − F(q̇)` for the plant, or use [`Chain::forward_dynamics`]). `None` if an
    /// articulated joint inertia `D_i` is not positive or the result is not finite.
    pub fn aba(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        self.kinematics(ws, q);
        let mut ia = [Matrix6::<f64>::zeros(); N];
        let mut pa = [Vector6::<f64>::zeros(); N];
        let mut c = [Vector6::<f64>::zeros(); N];
        let s: [Vector6<f64>; N] = core::array::from_fn(|i| ws.s[i].to_vector());
        let mut v = Motion::ZERO;
        for i in 0..N {
            let sdq = ws.s[i] * dq[i];
            v += sdq;
            c[i] = v.cross_motion(&sdq).to_vector();
            ia[i] = ws.inertia[i].matrix();
            pa[i] = v.cross_force(&ws.inertia[i].apply(&v)).to_vector();
        }
        let mut u_vec = [Vector6::<f64>::zeros(); N];
        let mut d = [0.0; N];
        let mut u = [0.0; N];
        for i in (0..N).rev() {
            let ui = ia[i] * s[i];
            let di = s[i].dot(&ui) + self.links[i].armature;
            if di.is_nan() || di <= 0.0 {
                return None;
            }
            let uu = tau[i] - s[i].dot(&pa[i]);
            if i > 0 {
                let ia_a = ia[i] - ui * (ui.transpose() / di);
                let pa_a = pa[i] + ia_a * c[i] + ui * (uu / di);
                ia[i - 1] += ia_a;
                pa[i - 1] += pa_a;
            }
            u_vec[i] = ui;
            d[i] = di;
            u[i] = uu;
        }
        let mut a = self.base_acceleration().to_vector();
        let mut ddq = SVector::<f64, N>::zeros();
        for i in 0..N {
            let ap = a + c[i];
            ddq[i] = (u[i] - u_vec[i].dot(&ap)) / d[i];
            a = ap + s[i] * ddq[i];
        }
        ddq.iter().all(|x| x.is_finite()).then_some(ddq)
    }

    /// Joint friction `F(q̇) = b q̇ + f_c sign(q̇)` (viscous and Coulomb; `sign(0) = 0`).
    pub fn friction_torque(&self, dq: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| {
            let l = &self.links[i];
            let s = if dq[i] > 0.0 {
                1.0
            } else if dq[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            l.viscous * dq[i] + l.coulomb * s
        })
    }

    /// The plant's accelerations `q̈ = M⁻¹ (τ − C q̇ − G − F(q̇))`, friction included (ABA).
    pub fn forward_dynamics(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        self.aba(ws, q, dq, &(tau - self.friction_torque(dq)))
    }

    /// Potential energy `V = −Σ m_k g · c_k`, J (zero with every centre of mass at the base
    /// origin's height), so that `G = ∂V/∂q`.
    pub fn potential_energy(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>) -> f64 {
        self.kinematics(ws, q);
        -ws.inertia
            .iter()
            .map(|i| self.gravity.dot(&i.h))
            .sum::<f64>()
    }

    /// Kinetic energy `½ q̇ᵀ M q̇`, J (armature included; `M` of [`Chain::crba_world`]).
    pub fn kinetic_energy(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> f64 {
        0.5 * dq.dot(&(self.crba_world(ws, q) * dq))
    }

    /// The effort limits as a vector, N·m (N).
    pub fn effort_limits(&self) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| self.links[i].effort_limit)
    }
}

impl<const N: usize> Manipulator<N> for Chain<N> {
    fn terms(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> DynamicsTerms<N> {
        self.terms_with(&mut Workspace::default(), q, dq)
    }

    /// `M` by the composite-rigid-body algorithm and `C q̇ + G` by Newton–Euler with `q̈ = 0`,
    /// on one forward kinematics: the Coriolis matrix itself (the costly part of `terms`) is
    /// not formed.
    fn mass_and_bias(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        let mut ws = Workspace::default();
        self.kinematics(&mut ws, q);
        self.composites(&mut ws);
        let m = self.crba_from_composites(&ws);
        let bias = self.rnea_after_kinematics(&ws, dq, &SVector::zeros());
        (m, bias)
    }

    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.crba(&mut Workspace::default(), q)
    }
}
