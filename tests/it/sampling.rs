//! The controller FMU through the C API (`dist/SlidingModeController.fmu`, loaded with the
//! `fmi` crate) at communication steps shorter than, equal to, not a multiple of and much
//! longer than its 1 ms sample period: every step is taken, and every output at every
//! communication point is bit for bit what `control::SampledController` gives for the same
//! inputs and steps (a fresh evaluation at sample instants, the held sample in between).
//!
//! Needs `./build-fmu.sh` first; a missing FMU fails the test.

use astsmc_fmu::control::{Controller, ControllerConfig, Inputs, Law, SampledController};
use astsmc_fmu::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
use astsmc_fmu::fmi::values::Array;
use astsmc_fmu::models::sliding_mode_controller::Var;
use fmi::fmi2::instance::{CoSimulation, Common};

use crate::common;

/// The controller's outputs in the order the test builds its expectation (tau, tau_cmd, e, s,
/// L, delta), from the model's own handles.
fn outputs() -> Vec<u32> {
    let arrays = |a: &[Array<2>]| a.iter().flat_map(|a| a.range()).collect::<Vec<_>>();
    let mut v = arrays(&[Var::Tau, Var::TauCmd, Var::E, Var::S]);
    v.push(Var::L.index());
    v.extend(arrays(&[Var::Delta]));
    v.into_iter().map(|v| v as u32).collect()
}

/// A plant-like input signal: the error decays, so that L both rises and falls.
fn inputs_at(t: f64) -> [f64; 10] {
    let e = 0.3 * (-t).exp() * (5.0 * t).cos();
    let q_ref = [0.5 * (0.2 * std::f64::consts::PI * t).cos(), 0.4 * t.sin()];
    [
        q_ref[0] + e,
        q_ref[1] - 0.5 * e,
        -0.3 * (-t).exp(),
        0.1 * (-t).exp(),
        q_ref[0],
        q_ref[1],
        -0.1 * (0.2 * std::f64::consts::PI * t).sin(),
        0.4 * t.cos(),
        0.0,
        -0.4 * t.sin(),
    ]
}

fn as_inputs(x: &[f64; 10]) -> Inputs<2> {
    Inputs::from_arrays(
        [x[0], x[1]],
        [x[2], x[3]],
        [x[4], x[5]],
        [x[6], x[7]],
        [x[8], x[9]],
    )
}

#[test]
fn every_step_size_gives_what_the_sampled_controller_gives() {
    let imp = astsmc_testkit::import("SlidingModeController");
    let (ins, outs) = (common::controller_inputs(), outputs());
    for h in [0.5e-3_f64, 1e-3, 1.5e-3, 3e-3, 32e-3, 0.1] {
        let mut inst = imp
            .instantiate_cs("sampling", false, false)
            .expect("instantiate");
        inst.setup_experiment(None, 0.0, None).expect("setup");
        inst.enter_initialization_mode().expect("enter");
        inst.exit_initialization_mode().expect("exit");
        let nominal = TwoLinkArm::new(TwoLinkParams::paper_nominal(), TwoLinkForm::Consistent);
        let c = Controller::new(ControllerConfig::table1(Law::Astsmc), nominal).unwrap();
        let mut want = SampledController::new(c, 1e-3, 0.0).unwrap();
        let (mut t, mut between, mut samples) = (0.0, 0, 0);
        let steps = (2.0 / h).round() as usize;
        for k in 0..steps {
            let x = inputs_at(t);
            inst.set_real(&ins, &x).expect("set inputs");
            let mut y = vec![0.0; outs.len()];
            inst.get_real(&outs, &mut y).expect("get outputs");
            let inp = as_inputs(&x);
            let (shown, at_t) = want.shown(&inp);
            let mut expected = Vec::new();
            for v in [shown.tau, shown.tau_cmd, shown.e, shown.s] {
                expected.extend_from_slice(v.as_slice());
            }
            expected.push(shown.state.l);
            expected.extend_from_slice(shown.state.delta.as_slice());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&y), bits(&expected), "h = {h}, point {k} (t = {t})");
            between += usize::from(at_t.is_none());
            inst.do_step(t, h, true).expect("step");
            samples += want.step(t, h, &inp, at_t).unwrap();
            t += h;
        }
        // The count of samples is the grid's: one per 1 ms up to the last step's end.
        assert_eq!(samples, (t / 1e-3 - 1e-6).ceil() as u64, "h = {h}");
        // Points between samples exist exactly when h is not a multiple of 1 ms.
        let multiple = ((h / 1e-3) - (h / 1e-3).round()).abs() < 1e-9;
        assert_eq!(
            between == 0,
            multiple,
            "h = {h}: {between} points between samples"
        );
        let l = {
            let mut y = [0.0];
            inst.get_real(&[Var::L.index() as u32], &mut y).expect("L");
            y[0]
        };
        assert!(l.is_finite() && l > 0.0, "h = {h}: L = {l}");
    }
}
