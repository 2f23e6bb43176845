//! The sample clock of the FMI 3 controller, through a small master of this test's own over
//! the built `dist/fmi3/*.fmu`: the closed loop trajectory -> controller <-> arm, Gauss-Seidel
//! at the communication step, with the controller under event mode (its clock activated at
//! every sample instant, the torque read while it is active) and without (the controller
//! samples by itself, as in FMI 2). Both give the same torques and the same arm motion, bit
//! for bit, with the step equal to the sample period and with two steps per period. A step
//! that passes a tick without taking it is refused.

use astsmc_testkit::inst3::{ERROR, Inst3, OK};
use astsmc_testkit::{Api3, layout3, model, vr3_of};

const TS: f64 = 1e-3;

/// The three FMUs and the value references the master uses.
struct Fmus {
    traj: Api3,
    ctrl: Api3,
    plant: Api3,
}

fn fmus() -> Fmus {
    Fmus {
        traj: Api3::from_dist("JointTrajectory"),
        ctrl: Api3::from_dist("SlidingModeController"),
        plant: Api3::from_dist("TwoLinkArm"),
    }
}

/// A run of `steps` communication steps of `h`; the controller clocked or not. Returns the
/// torque applied over each step and the arm's true angles after it.
fn closed_loop(f: &Fmus, clocked: bool, h: f64, steps: usize) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let (tm, cm, pm) = (
        model("JointTrajectory"),
        model("SlidingModeController"),
        model("TwoLinkArm"),
    );
    let mut traj = Inst3::new(&f.traj, tm.guid(), "traj", false, false).unwrap();
    let mut ctrl = Inst3::new(&f.ctrl, cm.guid(), "ctrl", clocked, false).unwrap();
    let mut plant = Inst3::new(&f.plant, pm.guid(), "plant", false, false).unwrap();
    let refs = [
        vr3_of(tm, "q_ref"),
        vr3_of(tm, "dq_ref"),
        vr3_of(tm, "ddq_ref"),
    ];
    let meas = [vr3_of(pm, "q"), vr3_of(pm, "dq")];
    let ctrl_in = [
        vr3_of(cm, "q"),
        vr3_of(cm, "dq"),
        vr3_of(cm, "q_ref"),
        vr3_of(cm, "dq_ref"),
        vr3_of(cm, "ddq_ref"),
    ];
    let tau_c = vr3_of(cm, "tau");
    let tau_p = vr3_of(pm, "tau");
    let q_true = vr3_of(pm, "q_true");
    let clock = layout3(cm).clock.expect("the controller's sample clock").vr;
    for i in [&mut traj, &mut ctrl, &mut plant] {
        assert_eq!(i.enter_init(0.0, None), OK);
        assert_eq!(i.exit_init(), OK);
    }
    let per_sample = (TS / h).round() as usize;
    let (mut taus, mut qs) = (Vec::new(), Vec::new());
    let mut tau = vec![0.0; 2];
    let mut t = 0.0;
    for k in 0..steps {
        let tick = k % per_sample == 0;
        let (s, r) = traj.get_f64(&refs, 6);
        assert_eq!(s, OK);
        let (s, m) = plant.get_f64(&meas, 4);
        assert_eq!(s, OK);
        let inputs: Vec<f64> = m.iter().chain(&r).copied().collect();
        if clocked && tick {
            assert_eq!(ctrl.set_clock(clock), OK, "{}", ctrl.last_message());
        }
        if !clocked || tick {
            assert_eq!(ctrl.set_f64(&ctrl_in, &inputs), OK);
            let (s, y) = ctrl.get_f64(&[tau_c], 2);
            assert_eq!(s, OK, "{}", ctrl.last_message());
            tau = y;
        }
        if clocked && tick {
            assert_eq!(ctrl.update(), (OK, false));
            assert_eq!(ctrl.enter_step_mode(), OK);
        }
        assert_eq!(plant.set_f64(&[tau_p], &tau), OK);
        for i in [&mut traj, &mut ctrl, &mut plant] {
            let (s, o) = i.step(t, h);
            assert_eq!(s, OK, "{}", i.last_message());
            assert!(!o.event_handling_needed && !o.early_return && !o.terminate_simulation);
        }
        t += h;
        if clocked && (k + 1) % per_sample == 0 {
            assert_eq!(ctrl.enter_event_mode(), OK);
        }
        taus.push([tau[0], tau[1]]);
        let (s, q) = plant.get_f64(&[q_true], 2);
        assert_eq!(s, OK);
        qs.push([q[0], q[1]]);
    }
    (taus, qs)
}

#[test]
fn ticks_at_the_sample_period_give_the_torques_of_the_unclocked_controller() {
    let f = fmus();
    for h in [TS, TS / 2.0] {
        let steps = (1.0 / h).round() as usize;
        let (tau_free, q_free) = closed_loop(&f, false, h, steps);
        let (tau_clocked, q_clocked) = closed_loop(&f, true, h, steps);
        assert_eq!(tau_free, tau_clocked, "torques, h = {h}");
        assert_eq!(q_free, q_clocked, "arm angles, h = {h}");
        // The loop is alive: the torque moves and the arm follows it.
        assert!(tau_free.first() != tau_free.last() && q_free.first() != q_free.last());
    }
}

#[test]
fn a_step_past_a_tick_not_taken_is_refused_and_says_so() {
    let f = fmus();
    let cm = model("SlidingModeController");
    let clock = layout3(cm).clock.unwrap().vr;
    let mut c = Inst3::new(&f.ctrl, cm.guid(), "ctrl", true, false).unwrap();
    assert_eq!(c.enter_init(0.0, None), OK);
    assert_eq!(c.exit_init(), OK);
    // The tick at 0 is due: leaving Event Mode without it is fine, stepping over it is not.
    assert_eq!(c.enter_step_mode(), OK);
    assert_eq!(c.step(0.0, TS).0, ERROR);
    assert!(
        c.last_message().contains("is due now"),
        "{}",
        c.last_message()
    );
    // A tick at the wrong time is refused too.
    let mut c = Inst3::new(&f.ctrl, cm.guid(), "ctrl", true, false).unwrap();
    assert_eq!(c.enter_init(0.0, None), OK);
    assert_eq!(c.exit_init(), OK);
    assert_eq!(c.set_clock(clock), OK);
    assert_eq!(c.update(), (OK, false));
    assert_eq!(c.enter_step_mode(), OK);
    assert_eq!(c.step(0.0, TS / 2.0).0, OK);
    assert_eq!(c.enter_event_mode(), OK);
    assert_eq!(c.set_clock(clock), ERROR);
    assert!(
        c.last_message().contains("next tick is at t = 0.001"),
        "{}",
        c.last_message()
    );
}
