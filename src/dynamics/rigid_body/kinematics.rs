//! Forward kinematics of a frame fixed to the last body (the tool frame): its pose in the
//! base frame and its geometric Jacobian, over the chain's own kinematics pass
//! ([`Chain::kinematics`]), so nothing allocates and the scratch is the dynamics' [`Workspace`].

use nalgebra::{SMatrix, SVector, Vector3};

use super::chain::{Chain, Workspace};
use super::spatial::{Motion, Se3};

impl<const N: usize> Chain<N> {
    /// Pose in the base frame of the frame `tool` fixed to the last body (`tool` is its
    /// placement in the last joint frame, after the joint motion): position (m) in `trans`,
    /// rotation matrix (columns: the tool's axes in base coordinates) in `rot`.
    pub fn tool_pose(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>, tool: &Se3) -> Se3 {
        self.kinematics(ws, q);
        Self::tool_pose_after_kinematics(ws, tool)
    }

    /// [`Chain::tool_pose`] on kinematics already in `ws`.
    pub fn tool_pose_after_kinematics(ws: &Workspace<N>, tool: &Se3) -> Se3 {
        match N {
            0 => *tool,
            _ => ws.pose[N - 1].compose(tool),
        }
    }

    /// The tool frame's pose and its 6×N geometric Jacobian in the base frame: rows 0..3 map
    /// `q̇` to the linear velocity of the tool's origin (m/s), rows 3..6 to the angular
    /// velocity (rad/s), both in base coordinates (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    /// Column i is `(a_i × (p − p_i), a_i)` for a revolute joint of axis `a_i` through
    /// `p_i`, and `(a_i, 0)` for a prismatic one.
    pub fn tool_jacobian(
        &self,
        ws: &mut Workspace<N>,
        q: &SVector<f64, N>,
        tool: &Se3,
    ) -> (Se3, SMatrix<f64, 6, N>) {
        self.kinematics(ws, q);
        let pose = Self::tool_pose_after_kinematics(ws, tool);
        let p = pose.trans;
        let mut j = SMatrix::<f64, 6, N>::zeros();
        for (i, s) in ws.s.iter().enumerate() {
            // s is the joint's motion at the base origin: (a, p_i × a) or (0, a); its
            // linear part at the tool's origin is v + w × p.
            let v: Vector3<f64> = s.v + s.w.cross(&p);
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&s.w);
        }
        (pose, j)
    }

    /// `J̇ q̇` of the tool frame at the kinematics in `ws` (after [`Chain::tool_jacobian`] or
    /// [`Chain::kinematics`] at the same `q`), for joint velocities `dq`: the tool's linear
    /// acceleration (rows 0..3) and angular acceleration (rows 3..6) in the base frame when
    /// `q̈ = 0`, so that `ẍ = J q̈ + J̇ q̇`. `p` is the tool origin in the base frame.
    ///
    /// In base-frame coordinates joint i's axis moves with its body, `Ṡ_i = v_i × S_i`
    /// (`v_i = Σ_{k≤i} S_k q̇_k`), so the last body's spatial acceleration at `q̈ = 0` is
    /// `a = Σ_i (v_i × S_i) q̇_i`; the classical acceleration of the point `p` is
    /// `a.v + a.w × p + ω × (v.v + ω × p)`, with `(ω, v.v)` the last body's velocity.
    pub fn tool_bias_acceleration(
        ws: &Workspace<N>,
        dq: &SVector<f64, N>,
        p: &Vector3<f64>,
    ) -> SVector<f64, 6> {
        let mut v = Motion::ZERO;
        let mut a = Motion::ZERO;
        for (i, s) in ws.s.iter().enumerate() {
            let si = Motion::new(s.w * dq[i], s.v * dq[i]);
            v = Motion::new(v.w + si.w, v.v + si.v);
            let c = v.cross_motion(&si);
            a = Motion::new(a.w + c.w, a.v + c.v);
        }
        let w = v.w;
        let lin = a.v + a.w.cross(p) + w.cross(&(v.v + w.cross(p)));
        SVector::<f64, 6>::new(lin.x, lin.y, lin.z, a.w.x, a.w.y, a.w.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::rigid_body::spatial::rotation_matrix;
    use crate::robots::Builtin;
    use nalgebra::Matrix3;

    /// The rotation vector of a small rotation `r` (log map to first order): vee of the skew
    /// part.
    fn small_angle(r: &Matrix3<f64>) -> Vector3<f64> {
        0.5 * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        )
    }

    fn check_jacobian<const N: usize>(chain: &Chain<N>, tool: &Se3, seed: u64) -> f64 {
        let mut rng = crate::rng::Xoshiro256::from_seed(seed);
        let mut ws = Workspace::<N>::default();
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = SVector::<f64, N>::from_fn(|_, _| rng.uniform_symmetric(3.0));
            let (pose, j) = chain.tool_jacobian(&mut ws, &q, tool);
            assert_eq!(pose, chain.tool_pose(&mut ws, &q, tool));
            let h = 1e-6;
            for i in 0..N {
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                let (pp, pm) = (
                    chain.tool_pose(&mut ws, &qp, tool),
                    chain.tool_pose(&mut ws, &qm, tool),
                );
                let dv = (pp.trans - pm.trans) / (2.0 * h);
                let dw = small_angle(&(pp.rot * pm.rot.transpose())) / (2.0 * h);
                let e = (dv - j.fixed_view::<3, 1>(0, i)).abs().max()
                    + (dw - j.fixed_view::<3, 1>(3, i)).abs().max();
                worst = worst.max(e);
            }
        }
        worst
    }

    #[test]
    fn the_jacobian_is_the_derivative_of_the_pose() {
        let tool = Se3::new(
            rotation_matrix(&Vector3::new(0.3, -0.5, 0.8).normalize(), 0.7),
            Vector3::new(0.05, -0.02, 0.12),
        );
        for b in [Builtin::Puma560, Builtin::Ur5] {
            let e = check_jacobian(&b.description().unwrap().chain::<6>().unwrap(), &tool, 1);
            assert!(e < 1e-8, "{}: {e:e}", b.name());
        }
        let panda = Builtin::Panda.description().unwrap().chain::<7>().unwrap();
        assert!(check_jacobian(&panda, &tool, 2) < 1e-8);
        // A prismatic joint and an axis other than z.
        let d = crate::robots::from_urdf_str(
            r#"<robot name="r"><link name="a"/>
            <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
            <link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
            <joint name="j1" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.1 0.2 0.3" rpy="0.4 0.5 0.6"/><axis xyz="0.6 0 0.8"/></joint>
            <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.3 -0.2 0.1" rpy="-0.4 0.2 0.1"/><axis xyz="0 1 0"/></joint>
            </robot>"#,
        )
        .unwrap();
        assert!(check_jacobian(&d.chain::<2>().unwrap(), &tool, 3) < 1e-8);
    }

    /// `J̇ q̇` against a central difference of `J(q + t q̇) q̇` in `t`.
    fn check_bias<const N: usize>(chain: &Chain<N>, tool: &Se3, seed: u64) -> f64 {
        let mut rng = crate::rng::Xoshiro256::from_seed(seed);
        let mut ws = Workspace::<N>::default();
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            let q = SVector::<f64, N>::from_fn(|_, _| rng.uniform_symmetric(3.0));
            let dq = SVector::<f64, N>::from_fn(|_, _| rng.uniform_symmetric(2.0));
            let (pose, _) = chain.tool_jacobian(&mut ws, &q, tool);
            let b = Chain::tool_bias_acceleration(&ws, &dq, &pose.trans);
            let h = 1e-6;
            let (_, jp) = chain.tool_jacobian(&mut ws, &(q + dq * h), tool);
            let (_, jm) = chain.tool_jacobian(&mut ws, &(q - dq * h), tool);
            let fd = (jp - jm) * dq / (2.0 * h);
            worst = worst.max((fd - b).abs().max() / (1.0 + b.abs().max()));
        }
        worst
    }

    #[test]
    fn the_bias_acceleration_is_the_derivative_of_the_jacobian_along_the_motion() {
        let tool = Se3::new(
            rotation_matrix(&Vector3::new(0.3, -0.5, 0.8).normalize(), 0.7),
            Vector3::new(0.05, -0.02, 0.12),
        );
        for b in [Builtin::Puma560, Builtin::Ur5] {
            let e = check_bias(&b.description().unwrap().chain::<6>().unwrap(), &tool, 4);
            assert!(e < 1e-7, "{}: {e:e}", b.name());
        }
        let panda = Builtin::Panda.description().unwrap().chain::<7>().unwrap();
        let e = check_bias(&panda, &tool, 5);
        assert!(e < 1e-7, "Panda: {e:e}");
    }

    #[test]
    fn the_puma_at_zero_is_its_dh_table() {
        // Standard DH at q = 0: x = a2 + a3, y = −d3 (the shoulder offset along z1 = −y0), z = d4 (+ d6 = 0).
        let d = Builtin::Puma560.description().unwrap();
        let chain = d.chain::<6>().unwrap();
        let p = chain.tool_pose(
            &mut Workspace::default(),
            &SVector::zeros(),
            &d.tool.placement,
        );
        assert!((p.trans - Vector3::new(0.4318 + 0.0203, -0.15005, 0.4318)).norm() < 1e-12);
        // A changed joint angle moves the tool: the check is not vacuous.
        let q1 = SVector::<f64, 6>::from_fn(|i, _| if i == 0 { 0.1 } else { 0.0 });
        let p1 = chain.tool_pose(&mut Workspace::default(), &q1, &d.tool.placement);
        assert!((p1.trans - p.trans).norm() > 1e-3);
    }
}
