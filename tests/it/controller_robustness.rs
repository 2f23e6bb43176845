//! Numerical robustness of the SlidingModeController FMU (dist/SlidingModeController.fmu,
//! through the `fmi` crate; variable names and defaults read from `MODELS`): over a grid of
//! extreme but finite inputs, for every combination of its enumeration parameters (law,
//! adaptive law, chi form), several exponents alpha and two sets of torque limits, every
//! Real output is finite and `tau_min <= tau <= tau_max` holds, both right after the inputs
//! are set (direct feedthrough) and after a step.
//!
//! The grid: tracking errors e = q - q_ref in {0, ±1e-300, ±1e-12, ±1e-3, ±1, ±pi, ±1e3} and
//! the switching points of mu where |e|^(1-alpha) = theta exactly (the float e* computed as
//! theta^(1/(1-alpha)) and its two neighbours, kept if the equality holds bit for bit in
//! f64, otherwise still tested); velocities in {0, ±1e-6, ±1, ±1e3} rad/s; reference
//! accelerations in {0, ±1e3} rad/s2.

use astsmc_fmu::fmi::model::{Causality, VarType};
use astsmc_testkit::{ModelEntry, reals, vr_of as vr};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};

use crate::common;

const ID: &str = "SlidingModeController";
const H: f64 = 1e-3;

fn model() -> &'static ModelEntry {
    astsmc_testkit::model(ID)
}

fn start(m: &ModelEntry, name: &str) -> f64 {
    m.variables()[vr(m, name) as usize]
        .start
        .expect("a start value")
}

/// The float e closest to the switching point |e|^(1-alpha) = theta, and its neighbours
/// (for alpha = 0.5, theta = 0.1 two of the three hit theta exactly in f64; for 0.2 and 0.8 one).
fn switching_points(alpha: f64, theta: f64) -> Vec<f64> {
    let e = theta.powf(1.0 / (1.0 - alpha));
    let exact: Vec<f64> = [
        f64::from_bits(e.to_bits() - 1),
        e,
        f64::from_bits(e.to_bits() + 1),
    ]
    .into_iter()
    .collect();
    exact
}

#[test]
fn outputs_stay_finite_and_saturated_over_extreme_inputs() {
    let m = model();
    let imp: Fmi2Import = astsmc_testkit::import(ID);

    // Every combination of the enumeration parameters.
    let enums: Vec<(u32, i32)> = m
        .variables()
        .iter()
        .enumerate()
        .filter_map(|(i, d)| match d.ty {
            VarType::Enumeration(e) if d.causality == Causality::Parameter => {
                Some((i as u32, e.items.len() as i32))
            }
            _ => None,
        })
        .collect();
    let mut combos: Vec<Vec<(u32, i32)>> = vec![vec![]];
    for &(v, n) in &enums {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (1..=n).map(move |k| {
                    let mut c = c.clone();
                    c.push((v, k));
                    c
                })
            })
            .collect();
    }
    let alphas = [start(m, "alpha"), 0.2, 0.8];
    let limits = [
        [
            start(m, "tau_min[1]"),
            start(m, "tau_max[1]"),
            start(m, "tau_min[2]"),
            start(m, "tau_max[2]"),
        ],
        [-3.0, 7.0, 0.5, 2.0],
    ];
    let ins = common::controller_inputs();
    let outs: Vec<u32> = reals(m, Causality::Output);
    let tau = [vr(m, "tau[1]"), vr(m, "tau[2]")];
    let limit_vrs = ["tau_min[1]", "tau_max[1]", "tau_min[2]", "tau_max[2]"].map(|n| vr(m, n));
    let theta = [start(m, "theta[1]"), start(m, "theta[2]")];

    let mut evaluations = 0usize;
    let mut failures: Vec<String> = Vec::new();
    for combo in &combos {
        for &alpha in &alphas {
            let mut errors = vec![0.0, 1e-300, 1e-12, 1e-3, 1.0, std::f64::consts::PI, 1e3];
            errors.extend(switching_points(alpha, theta[0]));
            errors.extend(switching_points(alpha, theta[1]));
            let errors: Vec<f64> = errors.iter().flat_map(|&e| [e, -e]).collect();
            let velocities = [0.0, 1e-6, -1e-6, 1.0, -1.0, 1e3, -1e3];
            let accels = [0.0, 1e3, -1e3];
            for lim in &limits {
                let label = format!("enums {combo:?}, alpha {alpha}, limits {lim:?}");
                let mut inst: InstanceCS = imp
                    .instantiate_cs("robust", false, false)
                    .expect("instantiate");
                for &(v, k) in combo {
                    inst.set_integer(&[v], &[k]).expect("enumeration");
                }
                inst.set_real(&[vr(m, "alpha")], &[alpha]).expect("alpha");
                inst.set_real(&limit_vrs, lim).expect("limits");
                inst.setup_experiment(None, 0.0, None).expect("setup");
                inst.enter_initialization_mode().expect("enter");
                if inst.exit_initialization_mode().is_err() {
                    failures.push(format!("{label}: initialization refused"));
                    continue;
                }
                let mut t = 0.0;
                let mut y = vec![0.0; outs.len()];
                let check = |y: &[f64], what: &str, failures: &mut Vec<String>| {
                    for (k, &x) in y.iter().enumerate() {
                        if !x.is_finite() {
                            failures.push(format!(
                                "{label}, {what}: {} = {x}",
                                m.variables()[outs[k] as usize].name
                            ));
                        }
                    }
                    for j in 0..2 {
                        let k = outs.iter().position(|&o| o == tau[j]).unwrap();
                        let (lo, hi) = (lim[2 * j], lim[2 * j + 1]);
                        if !(lo <= y[k] && y[k] <= hi) {
                            failures.push(format!(
                                "{label}, {what}: tau[{}] = {} outside [{lo}, {hi}]",
                                j + 1,
                                y[k]
                            ));
                        }
                    }
                };
                'grid: for (n, &e1) in errors.iter().enumerate() {
                    // Joint 2 runs through the same errors in the opposite order.
                    let e2 = errors[errors.len() - 1 - n];
                    for &dq in &velocities {
                        for &a in &accels {
                            let u = [e1, e2, dq, -dq, 0.0, 0.0, 0.0, 0.0, a, -a];
                            let what = format!("e = ({e1:e}, {e2:e}), dq = {dq}, ddq_ref = {a}");
                            if inst.set_real(&ins, &u).is_err() {
                                failures.push(format!("{label}, {what}: inputs refused"));
                                break 'grid;
                            }
                            inst.get_real(&outs, &mut y).expect("outputs");
                            check(&y, &format!("{what}, before the step"), &mut failures);
                            if inst.do_step(t, H, true).is_err() {
                                failures.push(format!("{label}, {what}: the step failed"));
                                break 'grid;
                            }
                            t += H;
                            inst.get_real(&outs, &mut y).expect("outputs");
                            check(&y, &format!("{what}, after the step"), &mut failures);
                            evaluations += 2;
                        }
                    }
                }
            }
        }
    }
    println!(
        "controller robustness: {} law combinations x {} alphas x {} limit sets, {evaluations} \
         evaluations, {} failures",
        combos.len(),
        alphas.len(),
        limits.len(),
        failures.len()
    );
    assert!(evaluations > 0);
    assert!(
        failures.is_empty(),
        "{} failures, the first 40:\n{}",
        failures.len(),
        failures[..failures.len().min(40)].join("\n")
    );
}
