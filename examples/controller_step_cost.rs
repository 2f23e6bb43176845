//! One robot controller step through the crate's own FMI 2 C functions, in-process (no
//! importer crate in between): `fmi2SetReal` of the 5N inputs, `fmi2DoStep`, `fmi2GetReal` of
//! the N torques `tau[i]`, with inputs that change every step as in a tracking run. For profiling
//! (`perf record`, `valgrind --tool=callgrind`: instruction counts per step are steady on a
//! loaded machine where times are not) and a quick before/after of a change.
//!
//! ```text
//! controller_step_cost [--robot panda|puma560|ur5] [--law 1..5] [--steps N] [--get-first]
//! ```
//!
//! `--get-first`: the order of a control loop and of a Gauss–Seidel master (set the inputs,
//! read the torques, step), where one evaluation of the law serves the outputs and the step;
//! without it, set, step, read (the outputs at the new time, with the inputs not yet updated:
//! a second evaluation, as an FMU with direct feedthrough must).
//!
//! Prints `ns_per_step X`: the thread's CPU time per step over the `N` steps (default 200 000)
//! after 10 000 warm-up steps.

use std::ffi::CString;
use std::hint::black_box;

use astsmc_fmu::fmi::model::Causality;
use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::timing::cpu_ns;
use astsmc_testkit::{Api, Recorder, reals, robot_model, vr_of};

const H: f64 = 1e-3;
const WARMUP: usize = 10_000;

/// The inputs q, dq, q_ref, dq_ref, ddq_ref of `n` joints near a tracking run, changing every
/// step, with errors that cross zero (tests/it/no_syscall.rs's).
fn input(n: usize, i: usize, t: f64) -> f64 {
    let j = (i % n) as f64;
    match i / n {
        0 => 0.5 * (0.2 * t).cos() + 0.05 * (7.0 * t + j).sin(),
        1 => -0.1 * (0.2 * t).sin() + 0.3 * (5.0 * t + j).cos(),
        2 => 0.5 * (0.2 * t).cos(),
        3 => -0.1 * (0.2 * t).sin(),
        _ => -0.02 * (0.2 * t).cos(),
    }
}

fn main() {
    let mut robot = "panda".to_string();
    let mut law = 1;
    let mut steps = 200_000usize;
    let mut get_first = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the option");
        match a.as_str() {
            "--robot" => robot = value(),
            "--law" => law = value().parse().expect("--law 1..5"),
            "--steps" => steps = value().parse().expect("--steps N"),
            "--get-first" => get_first = true,
            other => panic!("unknown argument {other}"),
        }
    }
    let api = Api::in_process();
    let (m, dir) = robot_model(&robot, "robot-controller", "SlidingModeController");
    let uri = format!("file://{}", dir.path().display());
    let name = CString::new("controller-step-cost").unwrap();
    let mut inst = Inst2::with(
        &api,
        &m.guid(),
        name.to_str().unwrap(),
        &uri,
        false,
        Recorder::default(),
    )
    .unwrap_or_else(|_| panic!("fmi2Instantiate failed"));
    assert_eq!(inst.setup(None), OK);
    assert_eq!(inst.set_integer(&[vr_of(&m, "controller")], &[law]), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK);
    let ins = reals(&m, Causality::Input);
    let n = ins.len() / 5;
    let outs: Vec<u32> = (1..=n).map(|i| vr_of(&m, &format!("tau[{i}]"))).collect();
    // The inputs of 10 s of steps, computed before the timed region and replayed in turn
    // (so that a count of instructions per step does not include them).
    let total = WARMUP + steps;
    let mut us = vec![0.0; WARMUP * ins.len()];
    for (k, u) in us.chunks_mut(ins.len()).enumerate() {
        for (i, x) in u.iter_mut().enumerate() {
            *x = input(n, i, k as f64 * H);
        }
    }
    let mut y = vec![0.0; outs.len()];
    let mut step = |k: usize, y: &mut [f64]| {
        let j = k % WARMUP;
        let u = &us[j * ins.len()..(j + 1) * ins.len()];
        let s = if get_first {
            let set = inst.set_real(&ins, u);
            let get = inst.get_real_into(&outs, y);
            (set, inst.step_at(k as f64 * H, H), get)
        } else {
            (
                inst.set_real(&ins, u),
                inst.step_at(k as f64 * H, H),
                inst.get_real_into(&outs, y),
            )
        };
        assert_eq!(s, (OK, OK, OK), "step {k}");
    };
    for k in 0..WARMUP {
        step(k, &mut y);
    }
    let t0 = cpu_ns();
    for k in WARMUP..total {
        step(k, &mut y);
        black_box(&y);
    }
    let ns = (cpu_ns() - t0) / steps as f64;
    let order = if get_first {
        "set, get, step"
    } else {
        "set, step, get"
    };
    println!(
        "{robot} law {law} ({order}): {} inputs, {} outputs",
        ins.len(),
        outs.len()
    );
    println!("ns_per_step {ns:.1}");
}
