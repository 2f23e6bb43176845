//! The robot plant's joint stops, drives and encoders (`plant::robot::{JointStops, Drives}`):
//! a joint driven into each stop at its drive's full torque stays within the documented
//! penetration, a bounce without damping keeps the energy to the integrator's accuracy, the
//! stops off and ideal drives are the plant without them bit for bit (and so is a run that
//! never reaches a stop), the torque lag follows `1 − exp(−t/T)`, the drive never applies
//! more than its limit, the encoder quantises, bad values are refused, and nothing allocates.

use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::plant::robot::{
    Drives, JointDisturbance, JointStops, LIMIT_PENETRATION, ROBOT_INTEGRATOR_DEFAULT, RobotPlant,
    RobotPlantParams, plant_chain, plant_defaults,
};
use astsmc_fmu::plant::{Integrator, RK4_DEFAULT_MAX_STEP};
use astsmc_fmu::robots::{Builtin, RobotDescription};
use astsmc_testkit::allocations_in;
use nalgebra::SVector;

fn described<const N: usize>(b: Builtin) -> (RobotDescription, Chain<N>) {
    let d = b.description().unwrap();
    let (a, v, c) = plant_defaults::<N>(&d).unwrap();
    let chain = plant_chain(&d, &a, &v, &c, 0.0, [0.0; 3]).unwrap();
    (d, chain)
}

fn mid<const N: usize>(d: &RobotDescription) -> [f64; N] {
    core::array::from_fn(|i| {
        let j = &d.joints[i];
        if j.lower.is_finite() && j.upper.is_finite() {
            0.5 * (j.lower + j.upper)
        } else {
            0.0
        }
    })
}

/// The FMU's defaults: stops of the description, drives at the effort limits.
fn fmu_params<const N: usize>(d: &RobotDescription, chain: &Chain<N>) -> RobotPlantParams<N> {
    let q_mid = mid::<N>(d);
    RobotPlantParams {
        q0: q_mid,
        stops: JointStops::for_description(d, chain, &q_mid).unwrap(),
        drives: Drives::for_chain(chain),
        ..RobotPlantParams::for_chain(chain)
    }
}

/// Joint `i` starts at rest on its stop (`side` −1 or +1) and is driven into it at the
/// drive's full torque for 0.3 s while the other joints get their gravity torque. Returns
/// the largest penetration and the documented bound `2 (L_i + max |G_i|) / k_i` (the
/// overshoot of a step on a spring, at most twice its static deflection, for the drive's
/// torque and the gravity load), and the penetration at the end.
fn drive_into_stop<const N: usize, const D: usize>(
    b: Builtin,
    i: usize,
    side: f64,
) -> (f64, f64, f64) {
    let (d, chain) = described::<N>(b);
    let mut p = fmu_params(&d, &chain);
    p.disturbance = JointDisturbance::none();
    let limit = if side > 0.0 {
        p.stops.upper[i]
    } else {
        p.stops.lower[i]
    };
    p.q0[i] = limit;
    let l = p.drives.torque_limit[i];
    let k = p.stops.stiffness[i];
    let mut plant = RobotPlant::<N, D>::new(chain.clone(), p, 0.0).unwrap();
    let mut ws = Workspace::<N>::default();
    let (mut worst, mut g_max, mut last) = (0.0f64, 0.0f64, 0.0);
    let h = 1e-3;
    for s in 0..300 {
        let q = plant.q_true();
        let g = chain.gravity_torque(&mut ws, &q);
        g_max = g_max.max(g[i].abs());
        let mut tau = g;
        tau[i] = side * l;
        plant.step(s as f64 * h, h, tau, SVector::zeros()).unwrap();
        last = side * (plant.q_true()[i] - limit);
        worst = worst.max(last);
        // Never more than the drive's limit, whatever the command.
        let applied = plant.drive_state().torque;
        assert!((0..N).all(|j| applied[j].abs() <= p.drives.torque_limit[j]));
    }
    (worst, 2.0 * (l + g_max) / k, last)
}

#[test]
fn a_joint_driven_into_each_stop_at_full_torque_stays_within_the_documented_penetration() {
    let mut report = Vec::new();
    macro_rules! robot {
        ($b:expr, $n:literal, $d:literal) => {
            let (desc, _) = described::<$n>($b);
            for i in 0..$n {
                if !(desc.joints[i].lower.is_finite() && desc.joints[i].upper.is_finite()) {
                    continue;
                }
                for side in [-1.0, 1.0] {
                    let (worst, bound, last) = drive_into_stop::<$n, $d>($b, i, side);
                    report.push(format!(
                        "{} joint {} side {side}: max {:.3} mrad, end {:.3} mrad, bound {:.3} mrad",
                        $b.name(),
                        i + 1,
                        worst * 1e3,
                        last * 1e3,
                        bound * 1e3
                    ));
                    assert!(worst > 0.0, "{}", report.last().unwrap());
                    assert!(worst <= bound, "{}", report.last().unwrap());
                }
            }
        };
    }
    robot!(Builtin::Puma560, 6, 12);
    robot!(Builtin::Panda, 7, 14);
    robot!(Builtin::Ur5, 6, 12);
    println!("{}", report.join("\n"));
    const { assert!(LIMIT_PENETRATION == 2e-3) };
}

/// Energy before and after joint 2 of the Panda (no gravity, damping or friction) bounces
/// off its upper stop with `integrator`: the relative change.
fn bounce_energy_change(integrator: Integrator) -> (f64, u64) {
    let (d, _) = described::<7>(Builtin::Panda);
    let (a, _, _) = plant_defaults::<7>(&d).unwrap();
    let mut chain = plant_chain(&d, &a, &[0.0; 7], &[0.0; 7], 0.0, [0.0; 3]).unwrap();
    chain.gravity = nalgebra::Vector3::zeros();
    let mut p = fmu_params(&d, &chain);
    p.disturbance = JointDisturbance::none();
    p.stops.damping = [0.0; 7];
    p.integrator = integrator;
    p.q0[1] = p.stops.upper[1] - 0.05;
    p.dq0 = [0.0; 7];
    p.dq0[1] = 1.0;
    let mut plant = RobotPlant::<7, 14>::new(chain, p, 0.0).unwrap();
    let e0 = plant.energy();
    let h = 1e-3;
    for s in 0..200 {
        plant
            .step(s as f64 * h, h, SVector::zeros(), SVector::zeros())
            .unwrap();
    }
    // Bounced back: inside the range, moving away from the stop.
    assert!(plant.at_limit()[1] == 0 && plant.dq_true()[1] < 0.0);
    assert_eq!(plant.drive_state().contacts, 1);
    ((plant.energy() - e0) / e0, plant.drive_state().contacts)
}

#[test]
fn a_bounce_without_damping_keeps_the_energy_to_the_integrators_accuracy() {
    let rk4 = |max_step| Integrator::Rk4 { max_step };
    let (e1, _) = bounce_energy_change(rk4(RK4_DEFAULT_MAX_STEP));
    let (e2, _) = bounce_energy_change(rk4(RK4_DEFAULT_MAX_STEP / 2.0));
    println!("relative energy change across the bounce: {e1:.3e} (max_step 1e-4), {e2:.3e} (5e-5)");
    assert!(e1.abs() < 1e-8, "{e1:e}");
    // Fourth order: half the step, a sixteenth of the error (8: margin for rounding).
    assert!(
        e2.abs() * 8.0 < e1.abs() || e1.abs() < 1e-13,
        "{e1:e} {e2:e}"
    );
}

#[test]
fn the_robot_default_integrator_does_not_step_over_a_stop() {
    // dopri54 takes RK4 sub-steps of at most the contact step near a stop: one contact, the
    // bounce back, and the energy kept as RK4 at 1e-4 s keeps it.
    let (e, contacts) = bounce_energy_change(ROBOT_INTEGRATOR_DEFAULT);
    println!("relative energy change across the bounce, robot default: {e:.3e}");
    assert_eq!(contacts, 1);
    assert!(e.abs() < 1e-8, "{e:e}");
}

/// Runs `steps` communication steps of a PUMA 560 with a smooth torque within its limits.
fn run<const N: usize, const D: usize>(
    chain: &Chain<N>,
    p: RobotPlantParams<N>,
    steps: usize,
) -> Vec<[f64; D]> {
    let mut plant = RobotPlant::<N, D>::new(chain.clone(), p, 0.0).unwrap();
    let mut out = Vec::new();
    let h = 1e-3;
    for s in 0..steps {
        let t = s as f64 * h;
        let tau = SVector::<f64, N>::from_fn(|i, _| 3.0 * (2.0 * t + i as f64).sin());
        plant.step(t, h, tau, SVector::zeros()).unwrap();
        out.push(core::array::from_fn(|k| {
            if k < N {
                plant.q_measured()[k]
            } else {
                plant.dq_measured()[k - N]
            }
        }));
    }
    out
}

#[test]
fn stops_off_or_never_reached_and_ideal_drives_are_the_plant_without_them_bit_for_bit() {
    let (d, chain) = described::<6>(Builtin::Puma560);
    for integrator in [
        Integrator::default(),
        Integrator::dopri_default(),
        ROBOT_INTEGRATOR_DEFAULT,
    ] {
        let base = RobotPlantParams {
            q0: mid::<6>(&d),
            integrator,
            noise_q: 1e-4,
            seed: 5,
            ..RobotPlantParams::for_chain(&chain)
        };
        let today = run::<6, 12>(&chain, base, 300);
        let mut off = fmu_params(&d, &chain);
        off.stops.enabled = false;
        let off = RobotPlantParams {
            stops: off.stops,
            drives: off.drives,
            ..base
        };
        assert_eq!(run::<6, 12>(&chain, off, 300), today, "{integrator:?} off");
        // On, but never reached: the same numbers.
        let on = RobotPlantParams {
            stops: JointStops {
                enabled: true,
                ..off.stops
            },
            ..off
        };
        assert_eq!(run::<6, 12>(&chain, on, 300), today, "{integrator:?} on");
        // Reached: different (the check is not vacuous).
        let mut tight = on;
        tight.stops.upper = core::array::from_fn(|i| on.q0[i] + 1e-3);
        tight.stops.lower = core::array::from_fn(|i| on.q0[i] - 1e-3);
        assert_ne!(
            run::<6, 12>(&chain, tight, 300),
            today,
            "{integrator:?} tight"
        );
    }
}

/// A single joint about the vertical (no gravity torque) of inertia `J` about its axis.
fn one_joint() -> (RobotDescription, Chain<1>, f64) {
    let d = astsmc_fmu::robots::from_dh_str(
        "name one\nconvention standard\n\
         joint j1 revolute a=0 alpha=0 d=0 mass=2 com=0.1,0,0 inertia=0.02,0,0,0.02,0,0.03 effort=5\n",
    )
    .unwrap();
    let chain = d.chain::<1>().unwrap();
    // About the axis: izz + m x² = 0.03 + 2 · 0.01.
    (d, chain, 0.05)
}

#[test]
fn the_torque_lag_follows_one_minus_exp_and_never_exceeds_the_limit() {
    let (_, chain, j) = one_joint();
    let t_c = 0.05;
    let cmd = 2.0;
    let mut p = RobotPlantParams::at_rest(JointDisturbance::none());
    p.drives.time_constant = [t_c];
    p.drives.torque_limit = [5.0];
    let mut plant = RobotPlant::<1, 2>::new(chain.clone(), p, 0.0).unwrap();
    let h = 1e-3;
    let (mut worst_tau, mut worst_q) = (0.0f64, 0.0f64);
    for s in 0..500 {
        plant
            .step(s as f64 * h, h, SVector::from([cmd]), SVector::zeros())
            .unwrap();
        let t = (s + 1) as f64 * h;
        let e = (-t / t_c).exp();
        worst_tau = worst_tau.max((plant.drive_state().torque[0] - cmd * (1.0 - e)).abs());
        // q = (τ/J) (t²/2 − T t + T² (1 − e^{−t/T})) for q(0) = q̇(0) = 0.
        let q = cmd / j * (0.5 * t * t - t_c * t + t_c * t_c * (1.0 - e));
        worst_q = worst_q.max((plant.q_true()[0] - q).abs());
    }
    println!("lag: torque error {worst_tau:.2e} N.m, position error {worst_q:.2e} rad");
    assert!(worst_tau < 1e-14, "{worst_tau:e}");
    assert!(worst_q < 1e-9, "{worst_q:e}");
    // A command beyond the limit: the drive gives at most its limit, approached by the lag.
    let mut plant = RobotPlant::<1, 2>::new(chain, p, 0.0).unwrap();
    for s in 0..500 {
        plant
            .step(s as f64 * h, h, SVector::from([-1e3]), SVector::zeros())
            .unwrap();
        let tau = plant.drive_state().torque[0];
        assert!(tau.abs() <= 5.0 && tau < 0.0);
    }
    assert!((plant.drive_state().torque[0] + 5.0).abs() < 5.0 * (-10.0f64).exp());
}

#[test]
fn the_encoder_quantises_the_measured_angle() {
    let (_, chain, _) = one_joint();
    let res = 2.0 * std::f64::consts::PI / 4096.0;
    let mut p = RobotPlantParams::at_rest(JointDisturbance::none());
    p.drives.encoder_resolution = [res];
    p.noise_q = 1e-3;
    p.seed = 9;
    let mut plant = RobotPlant::<1, 2>::new(chain.clone(), p, 0.0).unwrap();
    let mut distinct = std::collections::BTreeSet::new();
    for s in 0..300 {
        plant
            .step(
                s as f64 * 1e-3,
                1e-3,
                SVector::from([1.0]),
                SVector::zeros(),
            )
            .unwrap();
        let q = plant.q_measured()[0];
        let k = q / res;
        assert!(
            (k - k.round()).abs() < 1e-9,
            "{q} is not a multiple of {res}"
        );
        // Within half a step of the noisy angle.
        let x = plant.q_true()[0] + plant.state().noise[0];
        assert!((q - x).abs() <= 0.5 * res * (1.0 + 1e-12));
        distinct.insert(k.round() as i64);
    }
    assert!(distinct.len() > 10);
}

#[test]
fn bad_stops_and_drives_are_refused_with_their_name() {
    let (d, chain) = described::<6>(Builtin::Puma560);
    let good = fmu_params(&d, &chain);
    assert!(RobotPlant::<6, 12>::new(chain.clone(), good, 0.0).is_ok());
    let cases: [(&str, RobotPlantParams<6>); 8] = [
        ("joint 3: lower limit", {
            let mut p = good;
            p.stops.lower[2] = p.stops.upper[2];
            p
        }),
        ("joint 1: lower limit", {
            let mut p = good;
            p.stops.upper[0] = f64::NAN;
            p
        }),
        ("limit_stiffness[2]", {
            let mut p = good;
            p.stops.stiffness[1] = -1.0;
            p
        }),
        ("limit_damping[4]", {
            let mut p = good;
            p.stops.damping[3] = -0.5;
            p
        }),
        ("actuator_time_constant[5]", {
            let mut p = good;
            p.drives.time_constant[4] = -1e-3;
            p
        }),
        ("encoder_resolution[6]", {
            let mut p = good;
            p.drives.encoder_resolution[5] = -1e-4;
            p
        }),
        ("drive_torque_limit[1]", {
            let mut p = good;
            p.drives.torque_limit[0] = -1.0;
            p
        }),
        ("encoder_resolution[2]", {
            let mut p = good;
            p.drives.encoder_resolution[1] = f64::INFINITY;
            p
        }),
    ];
    for (name, p) in cases {
        let e = RobotPlant::<6, 12>::new(chain.clone(), p, 0.0).unwrap_err();
        assert!(e.starts_with(name), "{name}: {e}");
    }
    // Limits come from the description: a DH table with lower >= upper is refused.
    let e = astsmc_fmu::robots::from_dh_str(
        "convention standard\njoint j1 revolute a=0 alpha=0 d=0 mass=1 inertia=1,0,0,1,0,1 lower=1 upper=1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("lower limit 1 is not below upper limit 1"),
        "{e}"
    );
}

#[test]
fn steps_through_a_contact_with_a_lag_and_an_encoder_allocate_nothing() {
    let (d, chain) = described::<7>(Builtin::Panda);
    let mut p = fmu_params(&d, &chain);
    p.q0[3] = p.stops.upper[3] - 1e-3;
    p.drives.time_constant = [2e-3; 7];
    p.drives.encoder_resolution = [1e-4; 7];
    // dopri54 at 1e-12 too: the damper's force jumps as the joint enters its stop.
    let tight = Integrator::DormandPrince54 {
        rtol: 1e-12,
        atol: 1e-12,
        max_step: 1e-3,
    };
    for integrator in [
        Integrator::default(),
        Integrator::dopri_default(),
        ROBOT_INTEGRATOR_DEFAULT,
        tight,
    ] {
        p.integrator = integrator;
        let mut plant = RobotPlant::<7, 14>::new(chain.clone(), p, 0.0).unwrap();
        let mut tau = chain.gravity_torque(&mut Workspace::default(), &plant.q_true());
        tau[3] = 200.0;
        let (n, ()) = allocations_in(|| {
            for s in 0..100 {
                plant
                    .step(s as f64 * 1e-3, 1e-3, tau, SVector::zeros())
                    .unwrap();
                std::hint::black_box((plant.q_measured(), plant.at_limit(), plant.energy()));
            }
        });
        assert!(plant.drive_state().contacts >= 1, "{integrator:?}");
        assert_eq!(n, 0, "{integrator:?}");
    }
}
