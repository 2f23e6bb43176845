//! The pure-Rust closed loop (trajectory → controller → plant, no FMI) of the paper's
//! scenarios, and the controller's allocation-free update.
//!
//! "Bounded and converging" is defined on the true tracking error `e = q − q_ref` of
//! scenario 5.2 (‖e(0)‖∞ = 0.2 rad), for every law:
//! - bounded: `sup_{t > 0} ‖e(t)‖∞ ≤ ‖e(0)‖∞` (the error never exceeds its initial value);
//! - converged: `max_{10 ≤ t ≤ 20} ‖e‖∞ ≤ 0.2 ‖e(0)‖∞` (shrunk at least five-fold and kept
//!   there over the whole second period of the reference);
//! - not drifting: `max_{15..20} ‖e‖∞ ≤ 1.5 max_{5..10} ‖e‖∞`.
//!
//! Measured at the time of writing (Table 1 gains, σ = 0.05, 1 ms, RK4 plant), max ‖e‖∞ over
//! [10, 20] s: ASTSMC 9.47e-3, ASTSMCSC 9.47e-3 (identical: nothing saturates), ANFTSMC
//! 1.09e-5, ANSMC 2.05e-3, CTC_PD 2.72e-2 rad. The tests print the current values.

use astsmc_fmu::closed_loop::{ClosedLoop, LoopSpec, Record, run};
use astsmc_fmu::control::{AdaptiveLaw, ChiForm, Law};
use astsmc_testkit::allocations_in;

fn run_ok(spec: &LoopSpec) -> Record {
    run(spec).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn scenario_5_2_every_law_keeps_the_error_bounded_and_converging() {
    for law in Law::ALL {
        let r = run_ok(&LoopSpec::paper_5_2(law));
        assert_eq!(r.len(), 20_001);
        assert!((r.t[20_000] - 20.0).abs() < 1e-9);
        let e0 = r.max_abs_error(0.0, 0.0);
        assert!(
            (e0 - 0.2).abs() < 1e-15,
            "e(0) = q(0) − qd(0) = (0.2, −0.1)"
        );
        let after = r.max_abs_error(1e-9, 20.0);
        let (w1, w2, w3) = (
            r.max_abs_error(5.0, 10.0),
            r.max_abs_error(10.0, 20.0),
            r.max_abs_error(15.0, 20.0),
        );
        println!(
            "5.2 {:9} sup_(t>0)|e| = {after:.4e}, max|e| [5,10] = {w1:.3e}, [10,20] = {w2:.3e}, \
             [15,20] = {w3:.3e}, rms [10,20] = ({:.2e}, {:.2e}) rad",
            law.name(),
            r.rms_error(0, 10.0, 20.0),
            r.rms_error(1, 10.0, 20.0)
        );
        assert!(after <= e0, "{law:?}: error grew beyond e(0): {after}");
        assert!(w2 <= 0.2 * e0, "{law:?}: not converged: {w2}");
        assert!(w3 <= 1.5 * w1, "{law:?}: drifting: {w3} vs {w1}");
        assert!(r.tau.iter().flatten().all(|t| t.is_finite()));
    }
}

#[test]
fn the_dead_zone_sigma_sets_the_accuracy_of_astsmc() {
    // docs/paper-notes.md: under law (8) the error settles where ‖s‖ is of order σ.
    let tail = |sigma: f64| {
        let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
        spec.controller.st.sigma = sigma;
        let r = run_ok(&spec);
        r.max_abs_error(10.0, 20.0)
    };
    let t: Vec<f64> = [0.5, 0.05, 0.005].iter().map(|&s| tail(s)).collect();
    println!("ASTSMC max|e| over [10,20] for σ = 0.5, 0.05, 0.005: {t:?} rad");
    assert!(t[0] > t[1] && t[1] > t[2], "{t:?}");
}

#[test]
fn law_8_raises_and_lowers_l_while_law_40_only_raises_it() {
    let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
    let r8 = run_ok(&spec);
    spec.controller.st.adaptive_law = AdaptiveLaw::Ref29Eq40;
    let r40 = run_ok(&spec);
    let st = spec.controller.st;
    let ups = r8.l.windows(2).filter(|w| w[1] > w[0]).count();
    let downs = r8.l.windows(2).filter(|w| w[1] < w[0]).count();
    assert!(ups > 100 && downs > 100, "(8): {ups} rises, {downs} falls");
    let l_floor = st.l_min - st.r * spec.h;
    assert!(r8.l.iter().all(|&l| l >= l_floor - 1e-12));
    assert!(
        r40.l.windows(2).all(|w| w[1] >= w[0]),
        "(40) must never fall"
    );
    let (l8, l40) = (*r8.l.last().unwrap(), *r40.l.last().unwrap());
    println!("L(20 s): law (8) {l8:.3}, law (40) {l40:.3}");
    assert!(l40 > l8);
}

#[test]
fn scenario_5_4_saturation_bounds_hold_and_chi_returns_to_zero() {
    for (law, form) in [
        (Law::Astsmc, ChiForm::Printed),
        (Law::Astsmcsc, ChiForm::Printed),
        (Law::Astsmcsc, ChiForm::M0Scaled),
    ] {
        let mut spec = LoopSpec::paper_5_4(law);
        spec.controller.comp.form = form;
        let r = run_ok(&spec);
        assert!(r.tau.iter().flatten().all(|t| t.abs() <= 35.0));
        let saturated = r.tau.iter().zip(&r.tau_cmd).filter(|(a, b)| a != b).count();
        assert!(saturated > 0, "the scenario must saturate");
        let chi_max = r.chi.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let chi_end = r
            .chi
            .last()
            .unwrap()
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        println!(
            "5.4 {:8} {form:?}: saturated points {saturated}, max|e| [2,5] = {:.3e}, [5,20] = \
             {:.3e}, rms [0,5] = ({:.3e}, {:.3e}) rad, max|χ| = {chi_max:.3}, |χ(20)| = {chi_end:.1e}",
            law.name(),
            r.max_abs_error(2.0, 5.0),
            r.max_abs_error(5.0, 20.0),
            r.rms_error(0, 0.0, 5.0),
            r.rms_error(1, 0.0, 5.0)
        );
        if law == Law::Astsmcsc {
            assert!(chi_max > 0.0);
            // Once nothing saturates, χ̇ = −a χ brings χ back to 0.
            let last_sat = (0..r.len())
                .rev()
                .find(|&k| r.tau[k] != r.tau_cmd[k])
                .unwrap();
            assert!(
                r.t[last_sat] < 15.0,
                "still saturating at {}",
                r.t[last_sat]
            );
            assert!(chi_end < 1e-6 * chi_max, "χ(20) = {chi_end}");
        } else {
            assert_eq!(chi_max, 0.0);
        }
        assert!(r.max_abs_error(5.0, 20.0) < 0.05);
    }
}

#[test]
fn the_loop_is_deterministic_and_stepping_equals_run() {
    let spec = LoopSpec {
        steps: 3000,
        ..LoopSpec::paper_5_4(Law::Astsmcsc)
    };
    let a = run_ok(&spec);
    let b = run_ok(&spec);
    assert_eq!(a, b);
    let mut lp = ClosedLoop::new(&spec).unwrap();
    for k in 0..spec.steps {
        let out = lp.step().unwrap();
        assert_eq!([out.tau[0], out.tau[1]], a.tau[k], "k = {k}");
    }
    assert_eq!(lp.plant.q_true()[0], a.q[spec.steps][0]);
    assert_eq!(lp.t, a.t[spec.steps]);
}

#[test]
fn invalid_specs_are_rejected_with_reasons() {
    let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
    spec.controller.surface.alpha = 1.2;
    let e = run(&spec).unwrap_err();
    assert!(e.message.contains("alpha"), "{e}");
    let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
    spec.h = 0.02; // > L_min / r = 0.01 s: L would step below zero
    spec.steps = 2000;
    let e = run(&spec).unwrap_err();
    assert!(e.message.contains("L_min/r"), "{e}");
}

#[test]
fn a_control_update_does_not_allocate() {
    for law in Law::ALL {
        let mut spec = LoopSpec::paper_5_4(law);
        spec.controller.comp.form = ChiForm::M0Scaled;
        let mut lp = ClosedLoop::new(&spec).unwrap();
        let mut count = 0;
        for _ in 0..2000 {
            let inp = lp.inputs();
            let (n, out) = allocations_in(|| {
                let out = lp.controller.output(&inp);
                let again = lp.controller.output(&inp);
                assert_eq!(out, again);
                lp.controller.advance(&out, lp.h).unwrap();
                out
            });
            count += n;
            let h = lp.h;
            let t = lp.t;
            lp.plant
                .step(t, h, out.tau, nalgebra::Vector2::zeros())
                .unwrap();
            lp.t += h;
        }
        assert_eq!(count, 0, "{law:?} allocated {count} times in 2000 updates");
    }
    // The counter works (so the zero above means something).
    let (n, v) = allocations_in(|| std::hint::black_box(vec![1u8; 10]));
    drop(v);
    assert!(n > 0);
}

#[test]
fn under_noise_law_40_keeps_raising_l_and_law_8_does_not() {
    // Section 5.3: uniform noise in [-1e-3, 1e-3] rad on the measured angles.
    let mut spec = LoopSpec::paper_5_2(Law::Astsmc);
    spec.plant.noise_q = 1e-3;
    spec.plant.seed = 1;
    let r8 = run_ok(&spec);
    spec.controller.st.adaptive_law = AdaptiveLaw::Ref29Eq40;
    let r40 = run_ok(&spec);
    let st = spec.controller.st;
    let l8_max = r8.l.iter().cloned().fold(0.0, f64::max);
    let l40_end = *r40.l.last().unwrap();
    println!(
        "noise 1e-3: law (8) max|e| [10,20] = {:.3e} rad, L max {l8_max:.3}, L(20) {:.3}; \
         law (40) max|e| [10,20] = {:.3e} rad, L(20) {l40_end:.3}",
        r8.max_abs_error(10.0, 20.0),
        r8.l.last().unwrap(),
        r40.max_abs_error(10.0, 20.0)
    );
    // Noise keeps ‖s‖ > 0, so (40) raises L at r on every step: L(20) = L0 + 20 r.
    assert!((l40_end - (st.l0 + 20.0 * st.r)).abs() < 1e-9, "{l40_end}");
    assert!(
        l8_max < 0.1 * l40_end,
        "(8) must stay far below (40): {l8_max}"
    );
}
