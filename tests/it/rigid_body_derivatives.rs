//! The analytical derivatives of the plant's forward dynamics (`Chain::aba_derivatives`,
//! `Chain::rnea_derivatives`) against central differences of the functions they differentiate,
//! on every shipped robot and random chains, with armature and both friction forms. The
//! differences agree to 1e-9 of the largest entry or better, 3e-7 on the UR5 (whose light
//! wrist reaches 1e5 rad/s² here, and the differences carry that rounding); the bound, 1e-6
//! relative to the largest entry, is the differences' accuracy, not the analytic one (the
//! comparison with Pinocchio, tests/python/test_aba_derivatives_pinocchio.py, checks to 1e-9).

use astsmc_fmu::dynamics::rigid_body::{Chain, DerivativesWorkspace, Workspace};
use astsmc_fmu::rng::Xoshiro256;
use astsmc_fmu::robots::Builtin;
use nalgebra::{SMatrix, SVector};

use super::rigid_body::random_chain;

const TOL: f64 = 1e-6;
const STATES: usize = 30;

fn random_vec<const N: usize>(r: &mut Xoshiro256, a: f64) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|_, _| r.uniform_symmetric(a))
}

fn rel<const N: usize>(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, N>) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-12);
    (a - b).iter().fold(0.0f64, |m, x| m.max(x.abs())) / scale
}

/// Fourth-order central differences of `f` (N outputs) in each of the N inputs, step `h`
/// scaled to the input: `(−f(x+2h) + 8f(x+h) − 8f(x−h) + f(x−2h)) / 12h`. A step this
/// large keeps the rounding of accelerations of up to 1e5 rad/s² (the UR5's light wrist under
/// 20 N·m) out of the comparison.
fn central<const N: usize>(
    x: &SVector<f64, N>,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let mut jac = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let h = 1e-4 * (1.0 + x[j].abs());
        let mut at = |k: f64| {
            let mut y = *x;
            y[j] += k * h;
            f(&y)
        };
        let d = (at(-2.0) - at(2.0) + (at(1.0) - at(-1.0)) * 8.0) / (12.0 * h);
        jac.set_column(j, &d);
    }
    jac
}

/// Worst relative error of (∂q̈/∂q, ∂q̈/∂q̇, M⁻¹) against central differences of the plant's
/// forward dynamics, over random states; and checks that `ddq` is the plant's bit for bit.
fn worst_against_differences<const N: usize>(chain: &Chain<N>, v_s: f64, seed: u64) -> [f64; 3] {
    let mut r = Xoshiro256::from_seed(seed);
    let mut ws = DerivativesWorkspace::<N>::default();
    let mut kin = Workspace::<N>::default();
    let mut worst = [0.0f64; 3];
    for _ in 0..STATES {
        let q = random_vec::<N>(&mut r, 3.0);
        let dq = random_vec::<N>(&mut r, 2.0);
        let tau = random_vec::<N>(&mut r, 20.0);
        let d = chain.aba_derivatives(&mut ws, &q, &dq, &tau, v_s);
        assert!(d.is_finite());
        let mut fd = |q: &SVector<f64, N>, dq: &SVector<f64, N>, tau: &SVector<f64, N>| {
            chain
                .plant_forward_dynamics(&mut kin, q, dq, tau, v_s)
                .unwrap()
        };
        assert_eq!(d.ddq, fd(&q, &dq, &tau));
        let by_q = central(&q, |x| fd(x, &dq, &tau));
        let by_dq = central(&dq, |x| fd(&q, x, &tau));
        let by_tau = central(&tau, |x| fd(&q, &dq, x));
        for (w, e) in worst.iter_mut().zip([
            rel(&d.ddq_dq, &by_q),
            rel(&d.ddq_ddq, &by_dq),
            rel(&d.minv, &by_tau),
        ]) {
            *w = w.max(e);
        }
    }
    worst
}

/// The chain with armature and friction on every joint (random chains have none).
fn with_drive<const N: usize>(mut chain: Chain<N>, seed: u64) -> Chain<N> {
    let mut r = Xoshiro256::from_seed(seed);
    for l in chain.links.iter_mut() {
        l.armature = 0.5 * r.next_unit();
        l.viscous = 2.0 * r.next_unit();
        l.coulomb = 3.0 * r.next_unit();
    }
    chain
}

fn check<const N: usize>(name: &str, chain: &Chain<N>, seed: u64) {
    // 0: sign friction (Chain::forward_dynamics); 0.1 and 0.01 rad/s: the plant's tanh.
    for v_s in [0.0, 0.1, 0.01] {
        let w = worst_against_differences(chain, v_s, seed);
        println!(
            "{name} v_s={v_s}: dq {:.1e}, ddq {:.1e}, Minv {:.1e}",
            w[0], w[1], w[2]
        );
        for (what, e) in ["∂q̈/∂q", "∂q̈/∂q̇", "M⁻¹"].iter().zip(w) {
            assert!(
                e < TOL,
                "{name} v_s={v_s}: {what} off differences by {e:.2e}"
            );
        }
    }
}

fn builtin<const N: usize>(b: Builtin) -> Chain<N> {
    b.description().unwrap().chain::<N>().unwrap()
}

#[test]
fn forward_dynamics_derivatives_match_central_differences_on_the_shipped_robots() {
    check("puma560", &builtin::<6>(Builtin::Puma560), 1);
    check("panda", &builtin::<7>(Builtin::Panda), 2);
    check("ur5", &builtin::<6>(Builtin::Ur5), 3);
    check("two_link", &builtin::<2>(Builtin::TwoLink), 4);
}

#[test]
fn forward_dynamics_derivatives_match_central_differences_on_random_chains() {
    check("random1", &with_drive(random_chain::<1>(71), 71), 71);
    check("random2", &with_drive(random_chain::<2>(72), 72), 72);
    check("random4", &with_drive(random_chain::<4>(74), 74), 74);
    check("random8", &with_drive(random_chain::<8>(78), 78), 78);
}

#[test]
fn rnea_derivatives_match_central_differences() {
    fn go<const N: usize>(chain: &Chain<N>, seed: u64) {
        let mut r = Xoshiro256::from_seed(seed);
        let mut ws = DerivativesWorkspace::<N>::default();
        let mut kin = Workspace::<N>::default();
        for _ in 0..STATES {
            let (q, dq, ddq) = (
                random_vec::<N>(&mut r, 3.0),
                random_vec::<N>(&mut r, 2.0),
                random_vec::<N>(&mut r, 5.0),
            );
            let (by_q, by_dq) = chain.rnea_derivatives(&mut ws, &q, &dq, &ddq);
            let fq = central(&q, |x| chain.rnea(&mut kin, x, &dq, &ddq));
            let fdq = central(&dq, |x| chain.rnea(&mut kin, &q, x, &ddq));
            assert!(rel(&by_q, &fq) < TOL, "∂τ/∂q: {:.2e}", rel(&by_q, &fq));
            assert!(rel(&by_dq, &fdq) < TOL, "∂τ/∂q̇: {:.2e}", rel(&by_dq, &fdq));
        }
    }
    go(&builtin::<7>(Builtin::Panda), 81);
    go(&with_drive(random_chain::<5>(82), 82), 82);
}

#[test]
fn the_comparison_sees_a_wrong_model() {
    // Derivatives of a chain with 1 % more armature on one joint, against differences of the
    // right one: the check above would fail.
    let chain = builtin::<6>(Builtin::Puma560);
    let mut wrong = chain.clone();
    wrong.links[3].armature *= 1.01;
    let mut ws = DerivativesWorkspace::<6>::default();
    let mut kin = Workspace::<6>::default();
    let (q, dq, tau) = (
        SVector::<f64, 6>::from_element(0.3),
        SVector::<f64, 6>::from_element(-0.4),
        SVector::<f64, 6>::from_element(2.0),
    );
    let d = wrong.aba_derivatives(&mut ws, &q, &dq, &tau, 0.1);
    let by_tau = central(&tau, |x| {
        chain
            .plant_forward_dynamics(&mut kin, &q, &dq, x, 0.1)
            .unwrap()
    });
    assert!(rel(&d.minv, &by_tau) > 10.0 * TOL);
}

#[test]
fn friction_adds_its_slope_through_the_inverse_mass_matrix() {
    // ∂q̈/∂q̇ with friction − without = −M⁻¹ diag(∂F/∂q̇), exactly up to rounding.
    let chain = builtin::<7>(Builtin::Panda);
    let mut bare = chain.clone();
    for l in bare.links.iter_mut() {
        (l.viscous, l.coulomb) = (0.0, 0.0);
    }
    let mut ws = DerivativesWorkspace::<7>::default();
    let mut r = Xoshiro256::from_seed(91);
    for _ in 0..STATES {
        let (q, dq, tau) = (
            random_vec::<7>(&mut r, 3.0),
            random_vec::<7>(&mut r, 0.3),
            random_vec::<7>(&mut r, 20.0),
        );
        let with = chain.aba_derivatives(&mut ws, &q, &dq, &tau, 0.1);
        // Same q̈ for the bare chain: feed it the friction-compensated torque.
        let without = bare.aba_derivatives(
            &mut ws,
            &q,
            &dq,
            &(tau - chain.plant_friction(&dq, 0.1)),
            0.1,
        );
        let slope = SMatrix::<f64, 7, 7>::from_diagonal(&chain.plant_friction_slope(&dq, 0.1));
        let expected = without.ddq_ddq - with.minv * slope;
        assert!(rel(&with.ddq_ddq, &expected) < 1e-12);
        assert!(rel(&with.ddq_dq, &without.ddq_dq) < 1e-12);
    }
}

#[test]
fn non_finite_input_gives_nan_not_a_panic() {
    let chain = builtin::<6>(Builtin::Ur5);
    let mut ws = DerivativesWorkspace::<6>::default();
    let good = SVector::<f64, 6>::from_element(0.2);
    let mut bad = good;
    bad[2] = f64::NAN;
    for (q, dq, tau) in [(bad, good, good), (good, bad, good), (good, good, bad)] {
        let d = chain.aba_derivatives(&mut ws, &q, &dq, &tau, 0.1);
        assert!(!d.is_finite());
        assert!(d.ddq.iter().any(|x| x.is_nan()));
    }
    let mut inf = good;
    inf[0] = f64::INFINITY;
    assert!(
        !chain
            .aba_derivatives(&mut ws, &inf, &good, &good, 0.0)
            .is_finite()
    );
    // A chain whose mass matrix is singular (a massless last body without armature).
    let mut singular = chain.clone();
    singular.links[5].inertia = Default::default();
    singular.links[5].armature = 0.0;
    let d = singular.aba_derivatives(&mut ws, &good, &good, &good, 0.1);
    assert!(!d.is_finite());
    // The workspace is still good for the next call.
    assert!(
        chain
            .aba_derivatives(&mut ws, &good, &good, &good, 0.1)
            .is_finite()
    );
}

#[test]
fn the_differentiated_function_is_the_one_the_plant_integrates() {
    // One RK4 step of RobotPlant (no disturbance, no noise) against the same RK4 step of
    // plant_forward_dynamics on τ + τ_ext: equal to the bit, for tanh and sign friction.
    use astsmc_fmu::plant::Integrator;
    use astsmc_fmu::plant::integrate::{Work, rk4};
    use astsmc_fmu::plant::robot::{JointDisturbance, RobotPlant, RobotPlantParams};
    let chain = builtin::<6>(Builtin::Puma560);
    assert!(
        chain
            .links
            .iter()
            .all(|l| l.viscous > 0.0 && l.coulomb > 0.0)
    );
    let mut r = Xoshiro256::from_seed(95);
    for v_s in [0.1, 0.0] {
        let (q0, dq0) = (random_vec::<6>(&mut r, 2.0), random_vec::<6>(&mut r, 0.5));
        let (tau, tau_ext) = (random_vec::<6>(&mut r, 20.0), random_vec::<6>(&mut r, 5.0));
        let h = 1e-3;
        let params = RobotPlantParams {
            q0: q0.into(),
            dq0: dq0.into(),
            integrator: Integrator::Rk4 { max_step: h },
            coulomb_velocity: v_s,
            ..RobotPlantParams::at_rest(JointDisturbance::none())
        };
        let mut plant = RobotPlant::<6, 12>::new(chain.clone(), params, 0.0).unwrap();
        plant.step(0.0, h, tau, tau_ext).unwrap();
        let mut kin = Workspace::<6>::default();
        let mut rhs = |_t: f64, x: &SVector<f64, 12>| -> Result<SVector<f64, 12>, ()> {
            let q = SVector::<f64, 6>::from_fn(|i, _| x[i]);
            let dq = SVector::<f64, 6>::from_fn(|i, _| x[6 + i]);
            let ddq = chain
                .plant_forward_dynamics(&mut kin, &q, &dq, &(tau + tau_ext), v_s)
                .ok_or(())?;
            Ok(SVector::<f64, 12>::from_fn(|i, _| {
                if i < 6 { dq[i] } else { ddq[i - 6] }
            }))
        };
        let x0 = SVector::<f64, 12>::from_fn(|i, _| if i < 6 { q0[i] } else { dq0[i - 6] });
        let x1 = rk4(&mut rhs, 0.0, &x0, h, 1, &mut Work::default()).unwrap();
        assert_eq!(
            plant.q_true().as_slice(),
            &x1.as_slice()[..6],
            "v_s = {v_s}"
        );
        assert_eq!(
            plant.dq_true().as_slice(),
            &x1.as_slice()[6..],
            "v_s = {v_s}"
        );
    }
}
