//! The n-joint simulated arm (`plant::robot::RobotPlant`): it reproduces the 2-link `Plant`
//! on the 2-link description, conserves energy without torque and friction, dissipates it
//! with friction, reproduces its noise and its saved states bit for bit, refuses bad
//! parameters and inputs without changing its state, and allocates nothing per step.

use astsmc_fmu::dynamics::rigid_body::Chain;
use astsmc_fmu::plant::integrate::rk4;
use astsmc_fmu::plant::robot::{
    JointDisturbance, RobotPlant, RobotPlantParams, RobotPlantState, plant_chain, plant_defaults,
};
use astsmc_fmu::plant::{Integrator, Plant, PlantParams, StepFailure};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::allocations_in;
use nalgebra::{SVector, Vector2};

fn zero<const N: usize>() -> SVector<f64, N> {
    SVector::zeros()
}

/// The builtin's chain with the description's armature and friction (the plant defaults).
fn described<const N: usize>(b: Builtin) -> Chain<N> {
    let d = b.description().unwrap();
    let (a, v, c) = plant_defaults::<N>(&d).unwrap();
    plant_chain(&d, &a, &v, &c, 0.0, [0.0; 3]).unwrap()
}

/// The builtin's chain with its armature but no friction.
fn frictionless<const N: usize>(b: Builtin) -> Chain<N> {
    let d = b.description().unwrap();
    let (a, _, _) = plant_defaults::<N>(&d).unwrap();
    plant_chain(&d, &a, &[0.0; N], &[0.0; N], 0.0, [0.0; 3]).unwrap()
}

/// A state with positions and velocities away from zero.
fn moving<const N: usize>() -> ([f64; N], [f64; N]) {
    (
        core::array::from_fn(|i| 0.4 - 0.15 * i as f64),
        core::array::from_fn(|i| if i % 2 == 0 { 1.2 } else { -0.8 }),
    )
}

/// The 2-link torque sequence: smooth, large enough to swing the arm.
fn two_link_torque(t: f64) -> [f64; 2] {
    [20.0 * (3.0 * t).sin() + 10.0, 5.0 * (5.0 * t).cos()]
}

#[test]
fn the_two_link_description_reproduces_the_two_link_plant() {
    // The description is the paper's true arm: the 2-link Plant's default (paper_true,
    // consistent form, Section 5.2's disturbance and initial state).
    let old_params = PlantParams::default();
    assert_eq!(
        old_params.arm,
        astsmc_fmu::dynamics::TwoLinkParams::paper_true()
    );
    for (name, integrator) in [
        ("rk4", Integrator::default()),
        ("dopri54", Integrator::dopri_default()),
    ] {
        let mut old = Plant::new(
            PlantParams {
                integrator,
                noise_q: 1e-3,
                noise_dq: 1e-2,
                seed: 21,
                ..old_params
            },
            0.0,
        )
        .unwrap();
        let params = RobotPlantParams {
            q0: old_params.q0,
            dq0: old_params.dq0,
            noise_q: 1e-3,
            noise_dq: 1e-2,
            seed: 21,
            integrator,
            ..RobotPlantParams::at_rest(JointDisturbance::section_5_2())
        };
        let mut new =
            RobotPlant::<2, 4>::new(described::<2>(Builtin::TwoLink), params, 0.0).unwrap();
        let (mut dq_max, mut ddq_max) = (0.0f64, 0.0f64);
        let h = 1e-3;
        for k in 0..2000 {
            let t = k as f64 * h;
            let [a, b] = two_link_torque(t);
            let ext = [0.5 * (7.0 * t).sin(), -0.3];
            old.step(t, h, Vector2::new(a, b), Vector2::from(ext))
                .unwrap();
            new.step(t, h, SVector::from([a, b]), SVector::from(ext))
                .unwrap();
            dq_max = dq_max.max((old.q_true() - new.q_true()).abs().max());
            ddq_max = ddq_max.max((old.dq_true() - new.dq_true()).abs().max());
            // Same draws in the same order: the very same noise on the outputs.
            assert_eq!(old.state().noise, new.state().noise);
        }
        assert_eq!(new.state().t, old.state().t);
        println!("{name}: over 2 s, max |Δq| = {dq_max:.3e} rad, max |Δq̇| = {ddq_max:.3e} rad/s");
        assert!(dq_max <= 1e-9, "{name}: max |Δq| {dq_max:e}");
        // The arm really moved.
        assert!(new.q_true()[0] - old_params.q0[0] > 0.1 || new.dq_true().abs().max() > 0.1);
    }
}

/// Largest `|E(t) − E(0)| / (T(0) + |V(0)|)` over 10 s of communication steps `h` without
/// torque, friction or disturbance, and the range of the kinetic energy on the same scale.
fn energy_drift<const N: usize, const D: usize>(
    chain: Chain<N>,
    integrator: Integrator,
    h: f64,
) -> (f64, f64) {
    let (q0, dq0) = moving::<N>();
    let params = RobotPlantParams {
        q0,
        dq0,
        integrator,
        ..RobotPlantParams::at_rest(JointDisturbance::none())
    };
    let mut plant = RobotPlant::<N, D>::new(chain, params, 0.0).unwrap();
    let mut ws = Default::default();
    let c = plant.chain().clone();
    let kinetic =
        |p: &RobotPlant<N, D>, ws: &mut _| c.kinetic_energy(ws, &p.q_true(), &p.dq_true());
    let t0 = kinetic(&plant, &mut ws);
    let v0 = c.potential_energy(&mut ws, &plant.q_true());
    let e0 = plant.energy();
    assert_eq!(e0, t0 + v0);
    let scale = t0 + v0.abs();
    let (mut worst, mut kmin, mut kmax) = (0.0f64, t0, t0);
    let n = (10.0 / h).round() as usize;
    for k in 0..n {
        plant.step(k as f64 * h, h, zero(), zero()).unwrap();
        worst = worst.max((plant.energy() - e0).abs() / scale);
        let t = kinetic(&plant, &mut ws);
        kmin = kmin.min(t);
        kmax = kmax.max(t);
    }
    (worst, (kmax - kmin) / scale)
}

#[test]
fn energy_is_conserved_without_torque_and_friction() {
    let tight = Integrator::DormandPrince54 {
        rtol: 1e-12,
        atol: 1e-14,
        max_step: 1e-3,
    };
    let h = 1e-3;
    for (name, (drift, swing)) in [
        (
            "puma560",
            energy_drift::<6, 12>(frictionless(Builtin::Puma560), tight, h),
        ),
        (
            "panda",
            energy_drift::<7, 14>(frictionless(Builtin::Panda), tight, h),
        ),
    ] {
        println!(
            "{name}: dopri54 rtol 1e-12, atol 1e-14, 10 s: max |E(t) − E(0)| / (T(0) + |V(0)|) \
             = {drift:.3e} (kinetic energy range {swing:.3})"
        );
        assert!(drift <= 1e-9, "{name}: relative energy drift {drift:e}");
        // Not a trivial motion: kinetic and potential energy exchange a sizeable share.
        assert!(swing > 0.1, "{name}: kinetic range {swing}");
    }
}

/// Energy at every communication point over `seconds`, zero torque, no disturbance.
fn energies<const N: usize, const D: usize>(chain: Chain<N>, seconds: f64) -> Vec<f64> {
    let (q0, dq0) = moving::<N>();
    let params = RobotPlantParams {
        q0,
        dq0,
        ..RobotPlantParams::at_rest(JointDisturbance::none())
    };
    let mut plant = RobotPlant::<N, D>::new(chain, params, 0.0).unwrap();
    let mut out = vec![plant.energy()];
    let h = 1e-3;
    for k in 0..(seconds / h).round() as usize {
        plant.step(k as f64 * h, h, zero(), zero()).unwrap();
        out.push(plant.energy());
    }
    out
}

#[test]
fn friction_dissipates_energy() {
    // Monotonically, at every communication point. The PUMA's own viscous friction (0.2 to 9.5 N·m·s/rad), and the Panda (which has
    // none) with 0.5 N·m·s/rad on every joint; no Coulomb friction.
    let pd = Builtin::Puma560.description().unwrap();
    let (a, v, _) = plant_defaults::<6>(&pd).unwrap();
    let puma = plant_chain(&pd, &a, &v, &[0.0; 6], 0.0, [0.0; 3]).unwrap();
    let nd = Builtin::Panda.description().unwrap();
    let panda = plant_chain(&nd, &[0.0; 7], &[0.5; 7], &[0.0; 7], 0.0, [0.0; 3]).unwrap();
    // And the PUMA with its Coulomb friction as well (regularised, so still dissipative:
    // q̇ tanh(q̇ / v_s) >= 0).
    let full = described::<6>(Builtin::Puma560);
    for (name, e) in [
        ("puma560 viscous", energies::<6, 12>(puma, 3.0)),
        ("panda viscous", energies::<7, 14>(panda, 3.0)),
        ("puma560 viscous + Coulomb", energies::<6, 12>(full, 3.0)),
    ] {
        let rises = e.windows(2).filter(|w| w[1] >= w[0]).count();
        let lost = (e[0] - e[e.len() - 1]) / e[0].abs().max(1.0);
        println!(
            "{name}: energy {:.4} J -> {:.4} J over 3 s, {rises} non-decreasing steps",
            e[0],
            e[e.len() - 1]
        );
        assert_eq!(rises, 0, "{name}: energy rose in {rises} steps");
        assert!(lost > 0.01, "{name}: only {lost:e} of the energy lost");
    }
}

/// The plant of `params` with the regularised Coulomb law (v_s = 0.01 rad/s) after `steps`
/// steps of 1 ms under the torque `tau`.
fn regularised(
    chain: Chain<6>,
    params: RobotPlantParams<6>,
    tau: SVector<f64, 6>,
    steps: usize,
) -> RobotPlant<6, 12> {
    let params = RobotPlantParams {
        coulomb_velocity: 0.01,
        ..params
    };
    let mut plant = RobotPlant::<6, 12>::new(chain, params, 0.0).unwrap();
    for k in 0..steps {
        plant.step(k as f64 * 1e-3, 1e-3, tau, zero()).unwrap();
    }
    plant
}

#[test]
fn coulomb_velocity_zero_is_the_chain_forward_dynamics_exactly() {
    // With v_s = 0 and no disturbance, one RK4 step is the integrator over
    // `Chain::forward_dynamics`, bit for bit.
    let chain = described::<6>(Builtin::Puma560);
    let (q0, mut dq0) = moving::<6>();
    // Joint 1 slower than v_s = 0.01 rad/s, where the regularised law differs.
    dq0[0] = 0.002;
    let params = RobotPlantParams {
        q0,
        dq0,
        coulomb_velocity: 0.0,
        integrator: Integrator::default(),
        ..RobotPlantParams::at_rest(JointDisturbance::none())
    };
    let mut plant = RobotPlant::<6, 12>::new(chain.clone(), params, 0.0).unwrap();
    let tau = SVector::<f64, 6>::from_fn(|i, _| 3.0 - i as f64);
    let mut rhs = |_t: f64, x: &SVector<f64, 12>| -> Result<SVector<f64, 12>, ()> {
        let q = SVector::<f64, 6>::from_fn(|i, _| x[i]);
        let dq = SVector::<f64, 6>::from_fn(|i, _| x[6 + i]);
        let mut ws = Default::default();
        let ddq = chain.forward_dynamics(&mut ws, &q, &dq, &tau).ok_or(())?;
        Ok(SVector::from_fn(
            |i, _| if i < 6 { dq[i] } else { ddq[i - 6] },
        ))
    };
    let mut x = SVector::<f64, 12>::from_fn(|i, _| if i < 6 { q0[i] } else { dq0[i - 6] });
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        let mut w = Default::default();
        x = rk4(&mut rhs, t, &x, 1e-3, 10, &mut w).unwrap();
        plant.step(t, 1e-3, tau, zero()).unwrap();
        assert_eq!(plant.q_true().as_slice(), &x.as_slice()[..6], "step {k}");
        assert_eq!(plant.dq_true().as_slice(), &x.as_slice()[6..], "step {k}");
    }
    // The regularised law differs.
    let smooth = regularised(chain, params, tau, 50);
    let d = (smooth.q_true() - plant.q_true()).abs().max();
    assert!(d > 0.0 && d < 1e-2, "{d:e}");
}

#[test]
fn sticking_coulomb_friction_needs_the_regularisation_for_dopri() {
    // From rest under a load below the friction level, sign(q̇) has no classical solution:
    // the adaptive step collapses and the step fails cleanly (state kept). The regularised
    // law runs, and the joint creeps slower than v_s.
    let chain = described::<6>(Builtin::Puma560);
    let exact = RobotPlantParams {
        coulomb_velocity: 0.0,
        integrator: Integrator::dopri_default(),
        ..RobotPlantParams::at_rest(JointDisturbance::none())
    };
    // Gravity is compensated, and joint 1 pushed by half its Coulomb level.
    let mut ws = Default::default();
    let hold = chain.gravity_torque(&mut ws, &zero());
    let mut push = hold;
    push[0] += 0.5 * chain.links[0].coulomb;
    let mut plant = RobotPlant::<6, 12>::new(chain.clone(), exact, 0.0).unwrap();
    let before = plant.clone();
    let e = plant.step(0.0, 1e-3, push, zero()).unwrap_err();
    assert!(
        matches!(
            e.failure,
            StepFailure::TooManySteps | StepFailure::StepUnderflow(_)
        ),
        "{e}"
    );
    assert_eq!(plant, before);
    let smooth = regularised(chain, exact, push, 1000);
    let creep = smooth.dq_true()[0];
    // tanh(q̇ / v_s) = 1/2 at equilibrium: q̇ = v_s atanh(1/2) ≈ 0.0055 rad/s.
    let expect = 0.01 * 0.5f64.atanh();
    println!("creep of joint 1 after 1 s: {creep:.6} rad/s (equilibrium {expect:.6})");
    assert!(creep > 0.0 && creep < 0.01, "{creep}");
    assert!(
        (creep - expect).abs() < 0.05 * expect,
        "{creep} vs {expect}"
    );
}

fn noisy_panda(seed: u64, integrator: Integrator) -> RobotPlant<7, 14> {
    let chain = described::<7>(Builtin::Panda);
    let params = RobotPlantParams {
        q0: moving::<7>().0,
        noise_q: 1e-3,
        noise_dq: 2e-2,
        seed,
        integrator,
        ..RobotPlantParams::for_chain(&chain)
    };
    RobotPlant::new(chain, params, 0.0).unwrap()
}

/// Measured and true positions and velocities at each of `n` communication points.
fn measured_run(mut plant: RobotPlant<7, 14>, from: usize, n: usize) -> Vec<[SVector<f64, 7>; 4]> {
    let h = 1e-3;
    let mut out = vec![];
    for k in from..from + n {
        out.push([
            plant.q_measured(),
            plant.dq_measured(),
            plant.q_true(),
            plant.dq_true(),
        ]);
        let tau = SVector::<f64, 7>::from_fn(|i, _| (i as f64 - 3.0) * (k as f64 * h).cos());
        plant.step(k as f64 * h, h, tau, zero()).unwrap();
    }
    out
}

#[test]
fn same_seed_same_measurements_other_seed_other_noise_same_truth() {
    let a = measured_run(noisy_panda(5, Integrator::default()), 0, 300);
    let b = measured_run(noisy_panda(5, Integrator::default()), 0, 300);
    let c = measured_run(noisy_panda(6, Integrator::default()), 0, 300);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Noise enters the measurements only, never the motion.
    assert!(a.iter().zip(&c).all(|(x, y)| x[2..] == y[2..]));
    // Within the amplitudes (to the rounding of (true + noise) − true), and not zero.
    for r in &a {
        assert!((r[0] - r[2]).abs().max() <= 1e-3 * (1.0 + 1e-9));
        assert!((r[1] - r[3]).abs().max() <= 2e-2 * (1.0 + 1e-9));
        assert!((r[0] - r[2]).abs().max() > 0.0);
    }
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    for integrator in [Integrator::default(), Integrator::dopri_default()] {
        let mut plant = noisy_panda(9, integrator);
        let h = 1e-3;
        for k in 0..100 {
            plant.step(k as f64 * h, h, zero(), zero()).unwrap();
        }
        let saved: RobotPlantState<7, 14> = *plant.state();
        if matches!(integrator, Integrator::DormandPrince54 { .. }) {
            assert!(saved.h_next > 0.0);
        }
        let first = measured_run(plant.clone(), 100, 200);
        // Back into the same plant after it moved on, and into a fresh one (as a
        // deserialized FMU state is).
        let mut same = plant;
        for k in 100..150 {
            same.step(k as f64 * h, h, SVector::from_element(2.0), zero())
                .unwrap();
        }
        assert_ne!(*same.state(), saved);
        same.set_state(saved).unwrap();
        let mut fresh = noisy_panda(1234, integrator);
        fresh.set_state(saved).unwrap();
        // The seed is a parameter: a fresh plant built with another seed still continues
        // from the saved generator state.
        assert_eq!(measured_run(same, 100, 200), first, "{integrator:?}");
        assert_eq!(measured_run(fresh, 100, 200), first, "{integrator:?}");
    }
}

#[test]
fn bad_parameters_are_refused_with_their_name() {
    let chain = described::<6>(Builtin::Puma560);
    let base = RobotPlantParams::for_chain(&chain);
    let mut dist = base.disturbance;
    let cases: Vec<(RobotPlantParams<6>, &str)> = vec![
        (
            RobotPlantParams {
                q0: [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
                ..base
            },
            "q0[3]",
        ),
        (
            RobotPlantParams {
                dq0: [f64::INFINITY; 6],
                ..base
            },
            "dq0[1]",
        ),
        (
            RobotPlantParams {
                noise_q: -1e-3,
                ..base
            },
            "noise_q",
        ),
        (
            RobotPlantParams {
                noise_dq: f64::NAN,
                ..base
            },
            "noise_dq",
        ),
        (
            RobotPlantParams {
                coulomb_velocity: -0.01,
                ..base
            },
            "coulomb_velocity",
        ),
        (
            RobotPlantParams {
                integrator: Integrator::Rk4 { max_step: 0.0 },
                ..base
            },
            "max_step",
        ),
        (
            RobotPlantParams {
                integrator: Integrator::DormandPrince54 {
                    rtol: -1.0,
                    atol: 1e-10,
                    max_step: 1e-3,
                },
                ..base
            },
            "relative tolerance",
        ),
        (
            RobotPlantParams {
                integrator: Integrator::DormandPrince54 {
                    rtol: 1e-8,
                    atol: f64::NAN,
                    max_step: 1e-3,
                },
                ..base
            },
            "absolute tolerance",
        ),
        (
            RobotPlantParams {
                disturbance: JointDisturbance {
                    scale: f64::INFINITY,
                    ..dist
                },
                ..base
            },
            "disturbance_scale",
        ),
    ];
    let mut cases = cases;
    for (field, name) in [
        (0, "disturbance_amplitude[2]"),
        (1, "disturbance_frequency[2]"),
        (2, "disturbance_phase[2]"),
        (3, "disturbance_ripple[2]"),
    ] {
        let saved = dist;
        [
            &mut dist.amplitude,
            &mut dist.frequency,
            &mut dist.phase,
            &mut dist.ripple,
        ][field][1] = f64::NAN;
        cases.push((
            RobotPlantParams {
                disturbance: dist,
                ..base
            },
            name,
        ));
        dist = saved;
    }
    for (p, name) in cases {
        assert!(p.validate().is_err(), "{name}");
        let e = RobotPlant::<6, 12>::new(chain.clone(), p, 0.0).unwrap_err();
        assert!(e.starts_with(name), "{name}: {e}");
    }
    assert!(RobotPlant::<6, 12>::new(chain.clone(), base, 0.0).is_ok());
    let e = RobotPlant::<6, 12>::new(chain.clone(), base, f64::NAN).unwrap_err();
    assert!(e.contains("start time"), "{e}");
    // A chain built by hand is checked as well.
    for (k, name) in [(0, "armature[5]"), (1, "viscous[5]"), (2, "coulomb[5]")] {
        let mut c = chain.clone();
        let l = &mut c.links[4];
        *[&mut l.armature, &mut l.viscous, &mut l.coulomb][k] = -0.5;
        let e = RobotPlant::<6, 12>::new(c, base, 0.0).unwrap_err();
        assert!(e.starts_with(name), "{name}: {e}");
    }
    let mut c = chain;
    c.gravity[2] = f64::NAN;
    let e = RobotPlant::<6, 12>::new(c, base, 0.0).unwrap_err();
    assert!(e.starts_with("gravity"), "{e}");
}

#[test]
fn bad_inputs_are_refused_and_leave_the_state() {
    for integrator in [Integrator::default(), Integrator::dopri_default()] {
        let chain = described::<6>(Builtin::Puma560);
        let params = RobotPlantParams {
            noise_q: 1e-3,
            integrator,
            ..RobotPlantParams::for_chain(&chain)
        };
        let mut plant = RobotPlant::<6, 12>::new(chain, params, 0.0).unwrap();
        plant.step(0.0, 1e-3, zero(), zero()).unwrap();
        let before = plant.clone();
        let t = 1e-3;
        let nan = SVector::<f64, 6>::from_fn(|i, _| if i == 3 { f64::NAN } else { 0.0 });
        let inf = SVector::<f64, 6>::from_element(f64::NEG_INFINITY);
        for (tau, ext) in [(nan, zero()), (zero(), inf)] {
            let e = plant.step(t, 1e-3, tau, ext).unwrap_err();
            assert_eq!(e.failure, StepFailure::NonFiniteInput);
            assert_eq!(e.time, t);
            assert_eq!(plant, before);
        }
        for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = plant.step(t, h, zero(), zero()).unwrap_err();
            assert!(matches!(e.failure, StepFailure::BadStepSize(_)), "{e}");
            assert_eq!(plant, before);
        }
        let e = plant.step(f64::NAN, 1e-3, zero(), zero()).unwrap_err();
        assert!(matches!(e.failure, StepFailure::BadStepSize(_)), "{e}");
        // A step that would take hours is refused, not attempted.
        let e = plant.step(t, 1e9, zero(), zero()).unwrap_err();
        assert_eq!(e.failure, StepFailure::TooManySteps, "{integrator:?}");
        assert!(e.to_string().contains("internal steps"), "{e}");
        assert_eq!(plant, before);
        // A finite but absurd torque: q̇ overflows and the state turns non-finite mid-step.
        let e = plant
            .step(t, 1.0, SVector::from_element(1e300), zero())
            .unwrap_err();
        assert_eq!(
            e.failure,
            StepFailure::NonFiniteState,
            "{integrator:?}: {e}"
        );
        assert!(e.time >= t && e.time <= t + 1.0, "{e}");
        assert!(e.to_string().contains("non-finite"), "{e}");
        assert_eq!(plant, before);
        // And the plant still works, exactly as if nothing had been tried.
        let mut untouched = before.clone();
        plant.step(t, 1e-3, zero(), zero()).unwrap();
        untouched.step(t, 1e-3, zero(), zero()).unwrap();
        assert_eq!(plant, untouched);
    }
}

/// Allocations made by 100 communication steps of 1 ms (with noise and disturbance on).
fn step_allocations<const N: usize, const D: usize>(b: Builtin, integrator: Integrator) -> u64 {
    let chain = described::<N>(b);
    let params = RobotPlantParams {
        noise_q: 1e-3,
        noise_dq: 1e-2,
        integrator,
        ..RobotPlantParams::for_chain(&chain)
    };
    let mut plant = RobotPlant::<N, D>::new(chain, params, 0.0).unwrap();
    let tau = SVector::<f64, N>::from_element(1.0);
    let (n, e) = allocations_in(|| {
        let mut e = 0.0;
        for k in 0..100 {
            plant.step(k as f64 * 1e-3, 1e-3, tau, zero()).unwrap();
            e += plant.energy() + plant.q_measured().sum() + plant.dq_measured().sum();
        }
        e
    });
    assert!(e.is_finite());
    n
}

#[test]
fn a_step_allocates_nothing() {
    for integrator in [Integrator::default(), Integrator::dopri_default()] {
        let puma = step_allocations::<6, 12>(Builtin::Puma560, integrator);
        let panda = step_allocations::<7, 14>(Builtin::Panda, integrator);
        assert_eq!((puma, panda), (0, 0), "{integrator:?}");
    }
    // The count above can fail: building the chain from its description allocates.
    let (n, _) = allocations_in(|| described::<6>(Builtin::Puma560));
    assert!(n > 0);
}
