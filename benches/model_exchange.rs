//! The plants' Model Exchange face, FMI 2 and FMI 3, against the articulated-body algorithm
//! alone, side by side in one run (in-process C API, `Api::in_process`, `Api3::in_process`):
//! one integrator evaluation (`fmi2SetContinuousStates` + `fmi2GetDerivatives`, and
//! `fmi3SetContinuousStates` + `fmi3GetContinuousStateDerivatives`) against
//! `Chain::plant_forward_dynamics` (ABA with the plant's tanh friction: the same right-hand
//! side); one Jacobian column (`fmi2GetDirectionalDerivative`, `fmi3GetDirectionalDerivative`:
//! all 2N derivatives for one seed) and one row of the FMI 3 adjoint (`fmi3GetAdjointDerivative`
//! of the 2N derivatives by the states and inputs, 4N sensitivities) against
//! `Chain::aba_derivatives`, for the Panda (N = 7) and the PUMA 560 (N = 6). Each case runs in
//! rounds of 20 000 calls, interleaved; medians of the per-call time on the thread's CPU
//! clock, and their ratio. The machine may be shared: compare the ratios, not the times.
//!
//!     cargo bench --bench model_exchange

use std::hint::black_box;

use astsmc_fmu::dynamics::rigid_body::{DerivativesWorkspace, Workspace};
use astsmc_fmu::fmi::v3::variables::Layout3;
use astsmc_fmu::plant::robot::{COULOMB_VELOCITY_DEFAULT, plant_chain, plant_defaults};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::dist3::Api3;
use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::inst3::{Inst3, OK as OK3};
use astsmc_testkit::stats::median;
use astsmc_testkit::timing::cpu_ns;
use astsmc_testkit::{Api, Recorder, robot_model, vr_of};
use fmi_sys::fmi2::fmi2Type_fmi2ModelExchange;
use nalgebra::SVector;

const CALLS: usize = 20_000;
const ROUNDS: usize = 7;
/// The cases of one round, in the order they run and print.
const CASES: usize = 7;

fn per_call(f: &mut dyn FnMut(usize)) -> f64 {
    let t0 = cpu_ns();
    for k in 0..CALLS {
        f(k);
    }
    (cpu_ns() - t0) / CALLS as f64
}

fn robot<const N: usize>(api: &Api, api3: &Api3, name: &str, b: Builtin) {
    let (m, dir) = robot_model(name, "robot-arm", "RobotArm");
    let uri = format!("file://{}", dir.path().display());
    let mut i = Inst2::with_type(
        api,
        fmi2Type_fmi2ModelExchange,
        &m.guid(),
        "bench",
        &uri,
        false,
        Recorder::default(),
    )
    .unwrap_or_else(|_| panic!("{name}: no Model Exchange instance"));
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.exit(), OK);
    assert_eq!(i.new_discrete_states().0, OK);
    assert_eq!(i.enter_continuous_time_mode(), OK);
    let mut x = vec![0.0; 2 * N];
    assert_eq!(i.get_states(&mut x), OK);
    let tau: Vec<u32> = (1..=N).map(|k| vr_of(&m, &format!("tau[{k}]"))).collect();
    let torque: Vec<f64> = (0..N).map(|k| 2.0 * (k as f64 + 1.0).sin()).collect();
    assert_eq!(i.set_real(&tau, &torque), OK);
    for k in 0..N {
        x[N + k] = 0.3 * (k as f64).cos();
    }
    let ders: Vec<u32> = (1..=N)
        .map(|k| vr_of(&m, &format!("der(q[{k}])")))
        .chain((1..=N).map(|k| vr_of(&m, &format!("der(dq[{k}])"))))
        .collect();
    let q1 = vr_of(&m, "q[1]");

    // The same plant's FMI 3 face, at the same point: its variables are arrays of N.
    let resources = format!("{}/", dir.path().display());
    let mut i3 = Inst3::new_me(api3, &m.guid(), "bench3", &resources)
        .unwrap_or_else(|_| panic!("{name}: no FMI 3 Model Exchange instance"));
    assert_eq!(i3.enter_init(0.0, None), OK3);
    assert_eq!(i3.exit_init(), OK3);
    assert_eq!(i3.update().0, OK3);
    assert_eq!(i3.enter_continuous_time_mode(), OK3);
    let layout = Layout3::new(m.declarations).unwrap();
    let vr3 = |n: &str| layout.variables.iter().find(|v| v.name() == n).unwrap().vr;
    assert_eq!(i3.set_f64(&[vr3("tau")], &torque), OK3);
    let ders3 = [vr3("der(q)"), vr3("der(dq)")];
    let knowns3 = [vr3("q"), vr3("dq"), vr3("tau"), vr3("tau_ext")];
    let mut seed_q = vec![0.0; N];
    seed_q[0] = 1.0;
    let mut seed_row = vec![0.0; 2 * N];
    seed_row[N] = 1.0;
    let mut row = vec![0.0; 4 * N];

    let desc = b.description().unwrap();
    let (armature, viscous, coulomb) = plant_defaults::<N>(&desc).unwrap();
    let chain = plant_chain(&desc, &armature, &viscous, &coulomb, 0.0, [0.0; 3]).unwrap();
    let q = SVector::<f64, N>::from_fn(|k, _| x[k]);
    let dq = SVector::<f64, N>::from_fn(|k, _| x[N + k]);
    let t = SVector::<f64, N>::from_fn(|k, _| torque[k]);
    let mut ws = Workspace::<N>::default();
    let mut dws = DerivativesWorkspace::<N>::default();

    let mut dx = vec![0.0; 2 * N];
    let mut col = vec![0.0; 2 * N];
    let mut rounds: Vec<[f64; CASES]> = Vec::new();
    for _ in 0..ROUNDS {
        let mut t4 = [0.0; CASES];
        t4[0] = per_call(&mut |k| {
            let mut qk = q;
            qk[0] += 1e-9 * (k & 7) as f64;
            black_box(chain.plant_forward_dynamics(
                &mut ws,
                black_box(&qk),
                &dq,
                &t,
                COULOMB_VELOCITY_DEFAULT,
            ));
        });
        t4[1] = per_call(&mut |k| {
            x[0] = q[0] + 1e-9 * (k & 7) as f64;
            i.set_states(black_box(&x));
            i.get_derivatives(&mut dx);
            black_box(&dx);
        });
        t4[2] = per_call(&mut |k| {
            x[0] = q[0] + 1e-9 * (k & 7) as f64;
            i3.set_states(black_box(&x));
            i3.get_derivatives(&mut dx);
            black_box(&dx);
        });
        t4[3] = per_call(&mut |k| {
            let mut qk = q;
            qk[0] += 1e-9 * (k & 7) as f64;
            black_box(chain.aba_derivatives(
                &mut dws,
                black_box(&qk),
                &dq,
                &t,
                COULOMB_VELOCITY_DEFAULT,
            ));
        });
        t4[4] = per_call(&mut |k| {
            x[0] = q[0] + 1e-9 * (k & 7) as f64;
            i.set_states(black_box(&x));
            i.directional(&ders, &[q1], &[1.0], &mut col);
            black_box(&col);
        });
        t4[5] = per_call(&mut |k| {
            x[0] = q[0] + 1e-9 * (k & 7) as f64;
            i3.set_states(black_box(&x));
            i3.directional(&ders3, &knowns3[..1], &seed_q, &mut col);
            black_box(&col);
        });
        t4[6] = per_call(&mut |k| {
            x[0] = q[0] + 1e-9 * (k & 7) as f64;
            i3.set_states(black_box(&x));
            i3.adjoint(&ders3, &knowns3, &seed_row, &mut row);
            black_box(&row);
        });
        rounds.push(t4);
    }
    let med: [f64; CASES] =
        core::array::from_fn(|c| median(&rounds.iter().map(|r| r[c]).collect::<Vec<_>>()));
    let us = |c: usize| med[c] / 1e3;
    println!(
        "{name:8} ABA {:7.3} µs | FMI 2 SetContinuousStates+GetDerivatives {:7.3} µs, ratio {:.2} \
         | FMI 3 SetContinuousStates+GetContinuousStateDerivatives {:7.3} µs, ratio {:.2}",
        us(0),
        us(1),
        med[1] / med[0],
        us(2),
        med[2] / med[0]
    );
    println!(
        "{name:8} aba_derivatives {:7.3} µs | FMI 2 SetContinuousStates+GetDirectionalDerivative {:7.3} µs, ratio {:.2} \
         | FMI 3 SetContinuousStates+GetDirectionalDerivative {:7.3} µs, ratio {:.2} | FMI 3 SetContinuousStates+GetAdjointDerivative \
         {:7.3} µs, ratio {:.2}",
        us(3),
        us(4),
        med[4] / med[3],
        us(5),
        med[5] / med[3],
        us(6),
        med[6] / med[3]
    );
}

fn main() {
    let (api, api3) = (Api::in_process(), Api3::in_process());
    robot::<7>(&api, &api3, "panda", Builtin::Panda);
    robot::<6>(&api, &api3, "puma560", Builtin::Puma560);
}
