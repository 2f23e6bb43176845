//! The Panda plant on the benchmark motion of benches/pinocchio/mujoco_panda.py: its
//! trajectory and its cost per 1 ms step, for one integrator setting, so that a script can
//! set it beside other simulators at the same accuracy.
//!
//! ```text
//! plant_cost rk4 MAX_STEP                 RK4, ceil(1 ms / MAX_STEP) sub-steps (s)
//! plant_cost dopri54 RTOL ATOL MAX_STEP   adaptive Dormand–Prince 5(4)
//! ```
//!
//! The plant: the Panda's description with its armature and viscous friction, Coulomb
//! friction zero (another simulator's dry friction is not the same law), no disturbance, no
//! noise, at rest at `q0_i = 0.3 − 0.1 i` rad. The torque, held over each 1 ms step `k`:
//! `τ_i = g_i(q0) + 0.1 τmax_i sin(2 t_k + i)` (gravity held at `q0` plus a sinusoid of 10 %
//! of each effort limit, as benches/robot_plant.rs). Prints `armature`, `viscous`, `q0`, then
//! one `tau K τ…` and one `q K q…` line per step (q after step K, shortest round-trip form),
//! then `ns_per_step X`: the median over 21 runs of the 1 s motion of the thread's CPU time
//! per step.

use astsmc_fmu::dynamics::rigid_body::Workspace;
use astsmc_fmu::plant::Integrator;
use astsmc_fmu::plant::robot::{
    JointDisturbance, RobotPlant, RobotPlantParams, plant_chain, plant_defaults,
};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::stats::median;
use astsmc_testkit::timing::time_ns;
use nalgebra::SVector;

const N: usize = 7;
const H: f64 = 1e-3;
const STEPS: usize = 1000;

fn join(v: impl IntoIterator<Item = f64>) -> String {
    v.into_iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize| -> f64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or_else(|| {
            panic!("usage: plant_cost rk4 MAX_STEP | dopri54 RTOL ATOL MAX_STEP")
        })
    };
    let integrator = match args.first().map(String::as_str) {
        Some("rk4") => Integrator::Rk4 { max_step: num(1) },
        Some("dopri54") => Integrator::DormandPrince54 {
            rtol: num(1),
            atol: num(2),
            max_step: num(3),
        },
        _ => panic!("usage: plant_cost rk4 MAX_STEP | dopri54 RTOL ATOL MAX_STEP"),
    };
    let d = Builtin::Panda.description().unwrap();
    let (armature, viscous, _) = plant_defaults::<N>(&d).unwrap();
    let chain = plant_chain(&d, &armature, &viscous, &[0.0; N], 0.0, [0.0; 3]).unwrap();
    let q0: [f64; N] = core::array::from_fn(|i| 0.3 - 0.1 * i as f64);
    let hold = chain.gravity_torque(&mut Workspace::default(), &SVector::from(q0));
    let limits = chain.effort_limits();
    let torque = |k: usize| {
        let t = k as f64 * H;
        SVector::<f64, N>::from_fn(|i, _| hold[i] + 0.1 * limits[i] * (2.0 * t + i as f64).sin())
    };
    let taus: Vec<SVector<f64, N>> = (0..STEPS).map(torque).collect();
    let params = RobotPlantParams {
        q0,
        integrator,
        ..RobotPlantParams::at_rest(JointDisturbance::none())
    };
    let fresh = || RobotPlant::<N, { 2 * N }>::new(chain.clone(), params, 0.0).unwrap();
    println!("armature {}", join(armature));
    println!("viscous {}", join(viscous));
    println!("q0 {}", join(q0));
    let mut plant = fresh();
    for (k, tau) in taus.iter().enumerate() {
        plant.step(k as f64 * H, H, *tau, SVector::zeros()).unwrap();
        println!("tau {k} {}", join(tau.iter().copied()));
        println!("q {k} {}", join(plant.q_true().iter().copied()));
    }
    let runs: Vec<f64> = (0..21)
        .map(|_| {
            let mut plant = fresh();
            time_ns(|| {
                for (k, tau) in taus.iter().enumerate() {
                    plant.step(k as f64 * H, H, *tau, SVector::zeros()).unwrap();
                }
                std::hint::black_box(plant.q_true());
            }) / STEPS as f64
        })
        .collect();
    println!("ns_per_step {:.1}", median(&runs));
}
