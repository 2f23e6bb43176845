//! A robot plant on a benchmark motion: its trajectory and its cost per 1 ms step, for one
//! integrator setting, so that a script can set it beside a reference or another simulator
//! at the same accuracy (benches/pinocchio/mujoco_panda.py, benches/pinocchio/plant_integrators.py).
//!
//! ```text
//! plant_cost [--robot R] [--motion M] rk4 MAX_STEP                 RK4, ceil(1 ms / MAX_STEP) sub-steps (s)
//! plant_cost [--robot R] [--motion M] dopri54 RTOL ATOL MAX_STEP   adaptive Dormand–Prince 5(4)
//! ```
//!
//! `R`: `panda` (default), `puma560` or `ur5`. The plant starts at rest at `q0_i = 0.3 − 0.1 i`
//! rad; the torque, held over each 1 ms step `k`: `τ_i = g_i(q0) + 0.1 τmax_i sin(2 t_k + i)`
//! (gravity held at `q0` plus a sinusoid of 10 % of each effort limit). `M`:
//!
//! * `free` (default): the description's armature and viscous friction, Coulomb friction zero
//!   (another simulator's dry friction is not the same law), no disturbance;
//! * `bench`: the motion of benches/robot_plant.rs, `RobotPlantParams::for_chain`: the
//!   description's armature and friction (Coulomb regularised at the default `v_s`) and the
//!   default paper-style disturbance at scale 1 (100 Hz ripple included).
//!
//! No noise, no stops, ideal drives. Prints the model's plant parameters (`armature`,
//! `viscous`, `coulomb`, `coulomb_velocity`, `q0`, and the disturbance's `dist_scale`,
//! `dist_amplitude`, `dist_frequency`, `dist_phase`, `dist_ripple`), then one `tau K τ…` and
//! one `q K q…` line per step (q after step K, shortest round-trip form), then `evals_per_step
//! X` (right-hand sides per 1 ms step) and `ns_per_step X`: the median over 21 runs of the 1 s
//! motion of the thread's CPU time per step.

use astsmc_fmu::dynamics::rigid_body::Workspace;
use astsmc_fmu::plant::Integrator;
use astsmc_fmu::plant::robot::{
    JointDisturbance, RobotPlant, RobotPlantParams, plant_chain, plant_defaults,
};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::stats::median;
use astsmc_testkit::timing::time_ns;
use nalgebra::SVector;

const H: f64 = 1e-3;
const STEPS: usize = 1000;
const USAGE: &str = "usage: plant_cost [--robot panda|puma560|ur5] [--motion free|bench] \
                     rk4 MAX_STEP | dopri54 RTOL ATOL MAX_STEP";

fn join(v: impl IntoIterator<Item = f64>) -> String {
    v.into_iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn run<const N: usize, const D: usize>(robot: Builtin, bench: bool, integrator: Integrator) {
    let d = robot.description().unwrap();
    let (armature, viscous, coulomb) = plant_defaults::<N>(&d).unwrap();
    let coulomb = if bench { coulomb } else { [0.0; N] };
    let chain = plant_chain(&d, &armature, &viscous, &coulomb, 0.0, [0.0; 3]).unwrap();
    let q0: [f64; N] = core::array::from_fn(|i| 0.3 - 0.1 * i as f64);
    let hold = chain.gravity_torque(&mut Workspace::default(), &SVector::from(q0));
    let limits = chain.effort_limits();
    let torque = |k: usize| {
        let t = k as f64 * H;
        SVector::<f64, N>::from_fn(|i, _| hold[i] + 0.1 * limits[i] * (2.0 * t + i as f64).sin())
    };
    let taus: Vec<SVector<f64, N>> = (0..STEPS).map(torque).collect();
    let base = if bench {
        RobotPlantParams::for_chain(&chain)
    } else {
        RobotPlantParams::at_rest(JointDisturbance::none())
    };
    let params = RobotPlantParams {
        q0,
        integrator,
        ..base
    };
    let fresh = || RobotPlant::<N, D>::new(chain.clone(), params, 0.0).unwrap();
    let dist = &params.disturbance;
    println!("armature {}", join(armature));
    println!("viscous {}", join(viscous));
    println!("coulomb {}", join(coulomb));
    println!("coulomb_velocity {:e}", params.coulomb_velocity);
    println!("q0 {}", join(q0));
    let scale = if dist.kind == astsmc_fmu::plant::robot::JointDisturbanceKind::None {
        0.0
    } else {
        dist.scale
    };
    println!("dist_scale {scale:e}");
    println!("dist_amplitude {}", join(dist.amplitude));
    println!("dist_frequency {}", join(dist.frequency));
    println!("dist_phase {}", join(dist.phase));
    println!("dist_ripple {}", join(dist.ripple));
    let mut plant = fresh();
    let mut evals = 0u64;
    for (k, tau) in taus.iter().enumerate() {
        evals += plant
            .step(k as f64 * H, H, *tau, SVector::zeros())
            .unwrap()
            .rhs_evals;
        println!("tau {k} {}", join(tau.iter().copied()));
        println!("q {k} {}", join(plant.q_true().iter().copied()));
    }
    println!("evals_per_step {:.2}", evals as f64 / STEPS as f64);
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

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut option = |name: &str| -> Option<String> {
        let k = args.iter().position(|a| a == name)?;
        let v = args
            .get(k + 1)
            .cloned()
            .unwrap_or_else(|| panic!("{USAGE}"));
        args.drain(k..k + 2);
        Some(v)
    };
    let robot = option("--robot").unwrap_or_else(|| "panda".into());
    let bench = match option("--motion").as_deref() {
        None | Some("free") => false,
        Some("bench") => true,
        Some(m) => panic!("unknown motion {m}; {USAGE}"),
    };
    let num = |i: usize| -> f64 {
        args.get(i)
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{USAGE}"))
    };
    let integrator = match args.first().map(String::as_str) {
        Some("rk4") => Integrator::Rk4 { max_step: num(1) },
        Some("dopri54") => Integrator::DormandPrince54 {
            rtol: num(1),
            atol: num(2),
            max_step: num(3),
        },
        _ => panic!("{USAGE}"),
    };
    match robot.as_str() {
        "panda" => run::<7, 14>(Builtin::Panda, bench, integrator),
        "puma560" => run::<6, 12>(Builtin::Puma560, bench, integrator),
        "ur5" => run::<6, 12>(Builtin::Ur5, bench, integrator),
        r => panic!("unknown robot {r}; {USAGE}"),
    }
}
