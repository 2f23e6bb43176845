//! The rigid-body algorithms against each other, against the closed-form 2-link model, and
//! against physics: `Ṁ − 2C` skew-symmetric, `G = ∂V/∂q`, energy conserved without torque.

use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::dynamics::{Manipulator, TwoLinkArm, TwoLinkForm, TwoLinkParams};
use astsmc_fmu::plant::integrate::{Work, rk4};
use astsmc_fmu::rng::Xoshiro256;
use astsmc_fmu::robots::{Builtin, RobotDescription, from_urdf_str, to_urdf_string};
use nalgebra::{SMatrix, SVector};

fn builtin<const N: usize>(b: Builtin) -> Chain<N> {
    b.description().unwrap().chain::<N>().unwrap()
}

fn random_vec<const N: usize>(r: &mut Xoshiro256, a: f64) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|_, _| r.uniform_symmetric(a))
}

fn max_abs<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn every_shipped_description_parses_with_its_joint_count() {
    let counts = [
        (Builtin::Puma560, 6),
        (Builtin::Panda, 7),
        (Builtin::Ur5, 6),
        (Builtin::TwoLink, 2),
    ];
    for (b, n) in counts {
        let d = b
            .description()
            .unwrap_or_else(|e| panic!("{}: {e}", b.name()));
        assert_eq!(d.dof(), n, "{}", b.name());
    }
    let p = Builtin::Puma560.description().unwrap();
    let effort: Vec<f64> = p.joints.iter().map(|j| j.link.effort_limit).collect();
    assert_eq!(effort, [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]);
    // armature = G² Jm for joint 1: 62.6111² · 200e-6.
    assert!((p.joints[0].link.armature - 62.6111f64.powi(2) * 200e-6).abs() < 1e-15);
    let panda = Builtin::Panda.description().unwrap();
    let effort: Vec<f64> = panda.joints.iter().map(|j| j.link.effort_limit).collect();
    assert_eq!(effort, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
}

#[test]
fn two_link_description_agrees_with_the_closed_form_model() {
    let chain: Chain<2> = builtin(Builtin::TwoLink);
    let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::Consistent);
    let mut r = Xoshiro256::from_seed(21);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let q = random_vec::<2>(&mut r, 4.0);
        let dq = random_vec::<2>(&mut r, 5.0);
        let a = chain.terms(&q, &dq);
        let b = arm.terms(&q, &dq);
        let err = max_abs(&(a.m - b.m)) / (1.0 + max_abs(&b.m));
        let err = err.max(max_abs(&(a.c - b.c)) / (1.0 + max_abs(&b.c)));
        let err = err.max(max_abs(&(a.g - b.g)) / (1.0 + max_abs(&b.g)));
        worst = worst.max(err);
    }
    println!("two-link generic vs closed form: max relative error {worst:.3e}");
    assert!(worst < 1e-12, "max relative error {worst:e}");
}

/// `N = Ṁ − 2C`; Ṁ by the 5-point central difference along q̇ (step 1e-3, truncation error
/// of order 1e-13). Returns the largest `|N + Nᵀ|` relative to the largest `|Ṁ|`, `|C|`.
fn skew_error<const N: usize>(chain: &Chain<N>, seed: u64) -> f64 {
    let mut r = Xoshiro256::from_seed(seed);
    let mut ws = Workspace::<N>::default();
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let q = random_vec::<N>(&mut r, 3.0);
        let dq = random_vec::<N>(&mut r, 2.0);
        let h = 1e-3;
        let mut m_at = |s: f64| chain.crba(&mut ws, &(q + dq * s));
        let mdot = (m_at(-2.0 * h) - m_at(2.0 * h) + (m_at(h) - m_at(-h)) * 8.0) / (12.0 * h);
        let c = chain.coriolis_matrix(&mut ws, &q, &dq);
        let n = mdot - c * 2.0;
        let scale = max_abs(&mdot).max(max_abs(&c)).max(1e-300);
        worst = worst.max(max_abs(&(n + n.transpose())) / scale);
        // C q̇ is the velocity part of inverse dynamics.
        let zero = SVector::<f64, N>::zeros();
        let cdq = chain.rnea(&mut ws, &q, &dq, &zero) - chain.rnea(&mut ws, &q, &zero, &zero);
        let e = max_abs(&(c * dq - cdq)) / (1.0 + max_abs(&cdq));
        assert!(e < 1e-12, "C q̇ differs from RNEA by {e:e}");
    }
    worst
}

#[test]
fn mdot_minus_2c_is_skew_symmetric_for_every_shipped_robot() {
    let results = [
        ("puma560", skew_error(&builtin::<6>(Builtin::Puma560), 1)),
        ("panda", skew_error(&builtin::<7>(Builtin::Panda), 2)),
        ("ur5", skew_error(&builtin::<6>(Builtin::Ur5), 3)),
        ("two_link", skew_error(&builtin::<2>(Builtin::TwoLink), 4)),
        ("random8", skew_error(&random_chain::<8>(5), 5)),
        ("random3", skew_error(&random_chain::<3>(8), 6)),
    ];
    for (name, e) in results {
        println!("{name}: max |N + Nᵀ| / max(|Ṁ|, |C|) = {e:.3e}");
        assert!(e < 1e-9, "{name}: {e:e}");
    }
}

/// A random chain of revolute and prismatic joints, built through URDF text (so that the
/// parser is exercised too).
pub(crate) fn random_chain<const N: usize>(seed: u64) -> Chain<N> {
    let mut r = Xoshiro256::from_seed(seed);
    let mut s = String::from("<robot name=\"random\"><link name=\"l0\"/>");
    for i in 1..=N {
        let u = |r: &mut Xoshiro256| r.uniform_symmetric(1.0);
        // Principal moments satisfying the triangle inequality: I = (b+c, a+c, a+b), a,b,c ≥ 0.
        let (a, b, c) = (u(&mut r).abs(), u(&mut r).abs(), u(&mut r).abs());
        let kind = if r.next_unit() < 0.3 {
            "prismatic"
        } else {
            "revolute"
        };
        // `xyz=".." rpy=".."`: offsets up to `reach`, angles up to (3, 1.5, 3) rad; drawn in
        // the order they are written.
        let origin = |r: &mut Xoshiro256, reach: f64| {
            let [x, y, z, roll, pitch, yaw] =
                [reach, reach, reach, 3.0, 1.5, 3.0].map(|k| k * u(r));
            format!("xyz=\"{x} {y} {z}\" rpy=\"{roll} {pitch} {yaw}\"")
        };
        let inertial = origin(&mut r, 0.3);
        let mass = 0.2 + 2.0 * u(&mut r).abs();
        let (ixx, iyy, izz) = (0.1 * (b + c), 0.1 * (a + c), 0.1 * (a + b));
        let joint = origin(&mut r, 0.5);
        let axis = [u(&mut r), u(&mut r), u(&mut r) + 1.5];
        let parent = i - 1;
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin {inertial}/>\
             <mass value=\"{mass}\"/><inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/>\
             </inertial></link>\
             <joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{parent}\"/><child link=\"l{i}\"/>\
             <origin {joint}/><axis xyz=\"{} {} {}\"/>\
             <limit effort=\"10\" velocity=\"1\" lower=\"-1\" upper=\"1\"/></joint>",
            axis[0], axis[1], axis[2],
        );
    }
    s += "</robot>";
    from_urdf_str(&s).unwrap().chain::<N>().unwrap()
}

fn check_consistency<const N: usize>(chain: &Chain<N>, seed: u64) {
    let mut r = Xoshiro256::from_seed(seed);
    let mut ws = Workspace::<N>::default();
    for _ in 0..200 {
        let q = random_vec::<N>(&mut r, 3.0);
        let dq = random_vec::<N>(&mut r, 2.0);
        let ddq = random_vec::<N>(&mut r, 5.0);
        let t = chain.terms_with(&mut ws, &q, &dq);
        // RNEA = M q̈ + C q̇ + G.
        let tau = chain.rnea(&mut ws, &q, &dq, &ddq);
        let lhs = t.m * ddq + t.c * dq + t.g;
        assert!(max_abs(&(tau - lhs)) < 1e-11 * (1.0 + max_abs(&tau)));
        // What the control laws use: M and C q̇ + G without forming C.
        let (m, bias) = chain.mass_and_bias(&q, &dq);
        assert_eq!(m, t.m);
        assert_eq!(chain.crba_world(&mut ws, &q), t.m);
        // The standalone CRBA (its own forward pass) agrees to rounding.
        let m_fast = chain.crba(&mut ws, &q);
        assert_eq!(m_fast, m_fast.transpose());
        let e = max_abs(&(m_fast - t.m)) / max_abs(&t.m);
        assert!(e < 1e-14, "crba {e:e}");
        let want = t.c * dq + t.g;
        assert!(max_abs(&(bias - want)) < 1e-11 * (1.0 + max_abs(&want)));
        // ABA inverts RNEA.
        let back = chain.aba(&mut ws, &q, &dq, &tau).unwrap();
        assert!(max_abs(&(back - ddq)) < 1e-9 * (1.0 + max_abs(&ddq)));
        // M is symmetric positive definite.
        assert_eq!(t.m, t.m.transpose());
        assert!(t.m.cholesky().is_some());
        // G = ∂V/∂q.
        for i in 0..N {
            let mut e = SVector::<f64, N>::zeros();
            e[i] = 1e-6;
            let dv = (chain.potential_energy(&mut ws, &(q + e))
                - chain.potential_energy(&mut ws, &(q - e)))
                / 2e-6;
            assert!((dv - t.g[i]).abs() < 1e-6 * (1.0 + t.g[i].abs()), "G{i}");
        }
    }
}

#[test]
fn rnea_crba_coriolis_gravity_and_aba_agree() {
    check_consistency(&builtin::<6>(Builtin::Puma560), 31);
    check_consistency(&builtin::<7>(Builtin::Panda), 32);
    check_consistency(&builtin::<6>(Builtin::Ur5), 33);
    check_consistency(&builtin::<2>(Builtin::TwoLink), 34);
    check_consistency(&random_chain::<1>(35), 35);
    check_consistency(&random_chain::<5>(36), 36);
    check_consistency(&random_chain::<8>(37), 37);
}

#[test]
fn friction_enters_forward_dynamics_only() {
    let chain: Chain<6> = builtin(Builtin::Puma560);
    let mut ws = Workspace::<6>::default();
    let q = SVector::<f64, 6>::from_element(0.3);
    let dq = SVector::<f64, 6>::from_fn(|i, _| if i % 2 == 0 { 0.5 } else { -0.5 });
    let tau = SVector::<f64, 6>::from_element(1.0);
    let f = chain.friction_torque(&dq);
    for i in 0..6 {
        let l = &chain.links[i];
        assert_eq!(f[i], l.viscous * dq[i] + l.coulomb * dq[i].signum());
    }
    assert_eq!(
        chain.friction_torque(&SVector::<f64, 6>::zeros()),
        SVector::<f64, 6>::zeros()
    );
    let a = chain.forward_dynamics(&mut ws, &q, &dq, &tau).unwrap();
    let b = chain.aba(&mut ws, &q, &dq, &(tau - f)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, chain.aba(&mut ws, &q, &dq, &tau).unwrap());
}

#[test]
fn urdf_round_trip_keeps_the_dynamics() {
    fn check<const N: usize>(b: Builtin) {
        let d = b.description().unwrap();
        let back: RobotDescription = from_urdf_str(&to_urdf_string(&d)).unwrap();
        let armature: Vec<f64> = d.joints.iter().map(|j| j.link.armature).collect();
        let mut back = back.with_armature(&armature).unwrap();
        back.gravity = d.gravity;
        let (a, c) = (d.chain::<N>().unwrap(), back.chain::<N>().unwrap());
        let mut r = Xoshiro256::from_seed(41);
        for _ in 0..100 {
            let q = random_vec::<N>(&mut r, 3.0);
            let dq = random_vec::<N>(&mut r, 2.0);
            let (x, y) = (a.terms(&q, &dq), c.terms(&q, &dq));
            assert!(
                max_abs(&(x.m - y.m)) < 1e-12 * (1.0 + max_abs(&x.m)),
                "{}",
                b.name()
            );
            assert!(
                max_abs(&(x.c - y.c)) < 1e-12 * (1.0 + max_abs(&x.c)),
                "{}",
                b.name()
            );
            assert!(
                max_abs(&(x.g - y.g)) < 1e-12 * (1.0 + max_abs(&x.g)),
                "{}",
                b.name()
            );
        }
        assert_eq!(a.effort_limits(), c.effort_limits());
    }
    check::<6>(Builtin::Puma560);
    check::<7>(Builtin::Panda);
    check::<6>(Builtin::Ur5);
    check::<2>(Builtin::TwoLink);
}

/// Integrates 10 s without torque or friction with RK4 (step `dt`) and returns the largest
/// energy change relative to `T(0) + |V(0)|`.
fn energy_drift<const N: usize, const D: usize>(mut chain: Chain<N>, seed: u64, dt: f64) -> f64 {
    assert_eq!(D, 2 * N);
    for l in chain.links.iter_mut() {
        l.viscous = 0.0;
        l.coulomb = 0.0;
    }
    let mut r = Xoshiro256::from_seed(seed);
    let mut x = SVector::<f64, D>::zeros();
    for i in 0..N {
        x[i] = r.uniform_symmetric(2.0);
        x[N + i] = r.uniform_symmetric(1.0);
    }
    let mut ws = Workspace::<N>::default();
    let energy = |x: &SVector<f64, D>, ws: &mut Workspace<N>| {
        let q = SVector::<f64, N>::from_fn(|i, _| x[i]);
        let dq = SVector::<f64, N>::from_fn(|i, _| x[N + i]);
        let t = chain.kinetic_energy(ws, &q, &dq);
        let v = chain.potential_energy(ws, &q);
        (t + v, t + v.abs())
    };
    let (e0, scale) = energy(&x, &mut ws);
    let mut rhs = |_t: f64, x: &SVector<f64, D>| -> Result<SVector<f64, D>, ()> {
        let q = SVector::<f64, N>::from_fn(|i, _| x[i]);
        let dq = SVector::<f64, N>::from_fn(|i, _| x[N + i]);
        let mut w = Workspace::<N>::default();
        let ddq = chain.aba(&mut w, &q, &dq, &SVector::zeros()).ok_or(())?;
        Ok(SVector::<f64, D>::from_fn(|i, _| {
            if i < N { dq[i] } else { ddq[i - N] }
        }))
    };
    let mut work = Work::default();
    let steps = (10.0 / dt).round() as u64;
    let mut worst = 0.0f64;
    let per_call = 100;
    for k in 0..steps / per_call {
        x = rk4(
            &mut rhs,
            k as f64 * dt * per_call as f64,
            &x,
            dt * per_call as f64,
            per_call,
            &mut work,
        )
        .unwrap();
        worst = worst.max((energy(&x, &mut ws).0 - e0).abs() / scale);
    }
    worst
}

#[test]
fn energy_is_conserved_without_torque_and_friction() {
    let dt = 1e-4;
    let results = [
        (
            "puma560",
            energy_drift::<6, 12>(builtin(Builtin::Puma560), 51, dt),
        ),
        (
            "panda",
            energy_drift::<7, 14>(builtin(Builtin::Panda), 52, dt),
        ),
        ("ur5", energy_drift::<6, 12>(builtin(Builtin::Ur5), 53, dt)),
        (
            "two_link",
            energy_drift::<2, 4>(builtin(Builtin::TwoLink), 54, dt),
        ),
        (
            "random4",
            energy_drift::<4, 8>(random_chain::<4>(55), 55, dt),
        ),
    ];
    for (name, e) in results {
        println!("{name}: max |E(t) − E(0)| / (T(0) + |V(0)|) over 10 s, RK4 dt = {dt}: {e:.3e}");
        assert!(e < 1e-9, "{name}: {e:e}");
    }
}
