//! Zero heap allocations per communication step: `fmi2SetReal`, `fmi2DoStep` and
//! `fmi2GetReal` allocate nothing in steady state, for every model and every controller law;
//! nor do their FMI 3 twins (`fmi3SetFloat64`, `fmi3DoStep`, `fmi3GetFloat64`), and nor does
//! the controller's clocked path (clock activation, `fmi3UpdateDiscreteStates`, mode changes).
//! Serializing a saved FMU state allocates its bytes once, and asking its size nothing,
//! through either face.
//!
//! The exported C functions of the crate are called in-process (the crate is also an rlib:
//! [`Api::in_process`], through the kit's FMI 2 driver), so the test binary's counting
//! `#[global_allocator]` (`tests/it/main.rs`) sees every allocation the layer and the models
//! make. The allocator counts per thread, and only while a test switches counting on around
//! the calls, so the test harness's own threads, its output and the other tests running in
//! parallel do not disturb the counts.
//! A count, not a time: nothing here depends on the machine's speed.
//!
//! Logging is off (`loggingOn = fmi2False`), as in production: the only logger calls left are
//! errors and warnings, and the logger counts them, so the test also asserts that no error is
//! logged, and that a robot arm's first joint-stop contact is logged once as a warning, through
//! the layer's preallocated message buffers, allocating nothing.
//! The logger is the test kit's (it formats in C, into a stack buffer): its receiver only
//! counts, on the calling thread.

use std::cell::Cell;
use std::ffi::CString;
use std::sync::LazyLock;

use astsmc_fmu::fmi::model::Causality;
use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::{
    Api, LogCall, Model, ModelEntry, Receiver, allocations_in, model, reals, robot_model, vr_of,
};
use fmi_sys::fmi2::*;

thread_local! {
    /// Logger calls received on this thread (the layer logs on the caller's thread).
    static LOGGED: Cell<u64> = const { Cell::new(0) };
}

#[test]
fn the_counter_sees_allocations_inside_the_c_functions() {
    // Without this the zero counts below would prove nothing.
    let (n, v) = allocations_in(|| std::hint::black_box(vec![1.0f64; 8]));
    assert_eq!(n, 1);
    drop(v);
    // A failing step formats its reason and logs it: both allocate, inside fmi2DoStep.
    let m = model("Feedthrough");
    let mut inst = initialized(m, &[], &[]);
    let logged = LOGGED.with(Cell::get);
    let (n, s) = allocations_in(|| inst.step_at(0.0, -1.0));
    assert_eq!(s, fmi2Status_fmi2Error);
    assert!(n >= 1, "the error path of fmi2DoStep allocated {n} times");
    assert_eq!(LOGGED.with(Cell::get), logged + 1, "the error was logged");
}

// ----- the logger ------------------------------------------------------------------------

/// Counts the call on the calling thread; reads none of its arguments.
struct CountOnThread;

impl Receiver for CountOnThread {
    fn receive(&self, _call: &LogCall) {
        let _ = LOGGED.try_with(|n| n.set(n.get() + 1));
    }
}

// ----- one instance, through the C functions ---------------------------------------------

const H: f64 = 1e-3;

/// The crate's own FMI 2 functions, called in-process through the kit's driver.
static API: LazyLock<Api> = LazyLock::new(Api::in_process);

/// One instance, through the C functions, with the counting logger; freed on drop.
type Inst = Inst2<'static, CountOnThread>;

/// An initialized instance of `m` (logging off) with `ints` and `reals` set before
/// initialization.
fn initialized(m: &impl Model, ints: &[(&str, i32)], reals: &[(&str, f64)]) -> Inst {
    initialized_in(m, "/nonexistent", ints, reals)
}

/// An initialized instance whose `fmuResourceLocation` is the folder `resources`.
fn initialized_in(
    m: &impl Model,
    resources: &str,
    ints: &[(&str, i32)],
    reals: &[(&str, f64)],
) -> Inst {
    let name = format!("{}-zero-alloc", m.identifier());
    let uri = format!("file://{resources}");
    let mut inst = Inst::with(&API, &m.guid(), &name, &uri, false, CountOnThread)
        .unwrap_or_else(|_| panic!("{}: fmi2Instantiate failed", m.identifier()));
    assert_eq!(inst.setup(None), OK);
    for &(n, v) in ints {
        let vr = vr_of(m, n);
        assert_eq!(inst.set_integer(&[vr], &[v]), OK, "{n} = {v}");
    }
    for &(n, v) in reals {
        let vr = vr_of(m, n);
        assert_eq!(inst.set_real(&[vr], &[v]), OK, "{n} = {v}");
    }
    assert_eq!(inst.enter(), OK);
    // The controller logs the gain condition (11) as a warning, and returns fmi2OK.
    let s = inst.exit();
    assert_eq!(s, OK, "{}: exit init gave {s}", m.identifier());
    inst
}

/// Allocations counted in each of the three calls over the measured steps.
#[derive(Debug, Default, PartialEq)]
struct Counts {
    set_real: u64,
    do_step: u64,
    get_real: u64,
}

/// Warm-up steps (first evaluations, any lazily built state), then measured steps.
const WARMUP: usize = 200;
const MEASURED: usize = 2000;

/// Runs `WARMUP + MEASURED` communication steps of "set every Real input, fmi2DoStep, get
/// every Real output", with inputs that change every step (so every step recomputes), and
/// counts the allocations of each call over the measured ones.
fn count_steps(inst: &mut Inst, m: &impl Model, input: impl Fn(usize, f64) -> f64) -> Counts {
    let (counts, logged) = run_steps(inst, m, input);
    assert_eq!(
        logged,
        [0, 0],
        "{}: the logger was called on the hot path (warm-up, measured)",
        m.identifier()
    );
    counts
}

/// [`count_steps`] of a robot arm: its first stop contact, if any, is logged once as a
/// warning (and nothing else is logged); `measured` says whether that contact must fall in
/// the measured steps. Returns the counts and the number of contacts.
fn count_arm_steps(
    inst: &mut Inst,
    m: &impl Model,
    input: impl Fn(usize, f64) -> f64,
    measured: bool,
) -> (Counts, i32) {
    let (counts, logged) = run_steps(inst, m, input);
    let (s, contacts) = inst.get_integer(&[vr_of(m, "limit_contacts")]);
    assert_eq!(s, OK);
    let expected = u64::from(contacts[0] > 0);
    assert_eq!(
        logged[0] + logged[1],
        expected,
        "{}: {} contacts, logger calls (warm-up, measured) {logged:?}",
        m.identifier(),
        contacts[0]
    );
    if measured {
        assert_eq!(
            logged,
            [0, 1],
            "{}: the first contact was not measured",
            m.identifier()
        );
    }
    (counts, contacts[0])
}

/// The steps of [`count_steps`]: the counts, and the logger calls during the warm-up and
/// during the measured steps.
fn run_steps(
    inst: &mut Inst,
    m: &impl Model,
    input: impl Fn(usize, f64) -> f64,
) -> (Counts, [u64; 2]) {
    let ins = reals(m, Causality::Input);
    let outs = reals(m, Causality::Output);
    let mut u = vec![0.0; ins.len()];
    let mut y = vec![0.0; outs.len()];
    let mut counts = Counts::default();
    let logged = LOGGED.with(Cell::get);
    let mut at_warmup_end = logged;
    for k in 0..WARMUP + MEASURED {
        let t = k as f64 * H;
        for (i, x) in u.iter_mut().enumerate() {
            *x = input(i, t);
        }
        let (a, s1) = allocations_in(|| {
            if ins.is_empty() {
                OK
            } else {
                inst.set_real(&ins, &u)
            }
        });
        let (b, s2) = allocations_in(|| inst.step_at(t, H));
        let (c, s3) = allocations_in(|| inst.get_real_into(&outs, &mut y));
        assert_eq!(
            (s1, s2, s3),
            (OK, OK, OK),
            "{}: step {k} at t = {t}",
            m.identifier()
        );
        if k + 1 == WARMUP {
            at_warmup_end = LOGGED.with(Cell::get);
        }
        if k >= WARMUP {
            counts.set_real += a;
            counts.do_step += b;
            counts.get_real += c;
        }
    }
    assert!(y.iter().all(|x| x.is_finite()), "{}: {y:?}", m.identifier());
    let end = LOGGED.with(Cell::get);
    (counts, [at_warmup_end - logged, end - at_warmup_end])
}

fn assert_none(what: &str, c: Counts) {
    assert_eq!(
        c,
        Counts::default(),
        "{what}: allocations over {MEASURED} steady-state steps"
    );
    println!("{what}: 0 allocations in {MEASURED} x (fmi2SetReal, fmi2DoStep, fmi2GetReal)");
}

#[test]
fn joint_trajectory_steps_without_allocating() {
    let m = model("JointTrajectory");
    for (profile, name) in [
        (1, "sinusoid"),
        (2, "exponential"),
        (3, "constant"),
        (4, "quintic"),
    ] {
        let mut inst = initialized(m, &[("profile", profile)], &[]);
        assert_none(
            &format!("JointTrajectory {name}"),
            count_steps(&mut inst, m, |_, _| 0.0),
        );
    }
}

#[test]
fn two_link_arm_steps_without_allocating() {
    let m = model("TwoLinkArm");
    let torque = |i: usize, t: f64| match i {
        0 => 20.0 + 5.0 * t.sin(),
        1 => 8.0 * (2.0 * t).cos(),
        _ => 0.1 * t.cos(), // tau_ext
    };
    for (integrator, name) in [(1, "rk4"), (2, "dopri54")] {
        for noise in [0.0, 1e-3] {
            let mut inst = initialized(
                m,
                &[("integrator", integrator), ("seed", 3)],
                &[("noise_q", noise), ("noise_dq", noise)],
            );
            assert_none(
                &format!("TwoLinkArm {name} noise {noise}"),
                count_steps(&mut inst, m, torque),
            );
        }
    }
}

#[test]
fn the_controller_steps_without_allocating_for_every_law() {
    let m = model("SlidingModeController");
    // Inputs near a tracking run: q, dq, q_ref, dq_ref, ddq_ref with errors that cross zero,
    // so both branches of the surface and the adaptive law are taken.
    let input = |i: usize, t: f64| {
        let j = (i % 2) as f64;
        match i / 2 {
            0 => 0.5 * (0.2 * t).cos() + 0.05 * (7.0 * t + j).sin(),
            1 => -0.1 * (0.2 * t).sin() + 0.3 * (5.0 * t + j).cos(),
            2 => 0.5 * (0.2 * t).cos(),
            3 => -0.1 * (0.2 * t).sin(),
            _ => -0.02 * (0.2 * t).cos(),
        }
    };
    let laws = [
        (1, 1, 1, "ASTSMC law (8)"),
        (1, 2, 1, "ASTSMC law (40)"),
        (2, 1, 1, "ASTSMCSC printed chi"),
        (2, 1, 2, "ASTSMCSC M0-scaled chi"),
        (3, 1, 1, "ANFTSMC"),
        (4, 1, 1, "ANSMC"),
        (5, 1, 1, "CTC_PD"),
    ];
    for (law, adaptive, chi, name) in laws {
        // Limits of 5 N.m saturate, so ASTSMCSC's compensation (and its Cholesky solve for
        // the M0-scaled form) runs.
        for limit in [1e6, 5.0] {
            let mut inst = initialized(
                m,
                &[
                    ("controller", law),
                    ("adaptive_law", adaptive),
                    ("chi_form", chi),
                ],
                &[
                    ("tau_max[1]", limit),
                    ("tau_max[2]", limit),
                    ("tau_min[1]", -limit),
                    ("tau_min[2]", -limit),
                ],
            );
            assert_none(
                &format!("SlidingModeController {name}, limits {limit}"),
                count_steps(&mut inst, m, input),
            );
        }
    }
}

#[test]
fn robot_arms_controllers_and_trajectories_step_without_allocating_at_6_and_7_joints() {
    for (robot, n) in [("puma560", 6usize), ("panda", 7)] {
        let (m, dir) = robot_model(robot, "robot-controller", "SlidingModeController");
        let dir = dir.path().display().to_string();
        // Inputs q, dq, q_ref, dq_ref, ddq_ref of n joints each, errors crossing zero.
        let input = move |i: usize, t: f64| {
            let j = (i % n) as f64;
            match i / n {
                0 => 0.5 * (0.2 * t).cos() + 0.05 * (7.0 * t + j).sin(),
                1 => -0.1 * (0.2 * t).sin() + 0.3 * (5.0 * t + j).cos(),
                2 => 0.5 * (0.2 * t).cos(),
                3 => -0.1 * (0.2 * t).sin(),
                _ => -0.02 * (0.2 * t).cos(),
            }
        };
        for law in 1..=5 {
            // The description's effort limits bind for these errors on the wrist joints.
            let mut inst = initialized_in(&m, &dir, &[("controller", law)], &[]);
            assert_none(
                &format!("{robot} SlidingModeController law {law}"),
                count_steps(&mut inst, &m, input),
            );
        }
        let (m, dir) = robot_model(robot, "robot-arm", "RobotArm");
        let dir_arm = dir.path().display().to_string();
        // Torques near gravity compensation scale, changing every step; both integrators.
        let torque = move |i: usize, t: f64| {
            if i < n {
                5.0 * (t + i as f64).sin()
            } else {
                0.0
            }
        };
        for (integrator, name) in [(1, "rk4"), (2, "dopri54")] {
            let mut inst = initialized_in(
                &m,
                &dir_arm,
                &[("integrator", integrator), ("seed", 3)],
                &[("noise_q", 1e-3)],
            );
            let (counts, contacts) = count_arm_steps(&mut inst, &m, torque, false);
            assert_none(
                &format!("{robot} arm {name} ({contacts} stop contacts)"),
                counts,
            );
            // Joint 1 (about the vertical) pushed into its upper stop, through a torque lag
            // and an encoder: the stops' and drives' paths.
            let d = astsmc_fmu::robots::Builtin::from_name(robot)
                .unwrap()
                .description()
                .unwrap();
            let mut inst = initialized_in(
                &m,
                &dir_arm,
                &[("integrator", integrator)],
                &[
                    ("q0[1]", d.joints[0].upper - 1e-3),
                    ("actuator_time_constant[1]", 0.01),
                    ("encoder_resolution[1]", 1e-4),
                ],
            );
            let push = |i: usize, _t: f64| if i == 0 { 50.0 } else { 0.0 };
            let (counts, contacts) = count_arm_steps(&mut inst, &m, push, false);
            assert!(contacts > 0);
            assert_none(&format!("{robot} arm {name} at a stop"), counts);
        }
        // The first stop contact of the run inside the measured steps: joint 1 at rest 50
        // mrad below its upper stop, pushed at 50 N.m from t = 0.3 s; its warning is logged
        // once, through the logger's preallocated buffer.
        for (integrator, name) in [(1, "rk4"), (2, "dopri54")] {
            let d = astsmc_fmu::robots::Builtin::from_name(robot)
                .unwrap()
                .description()
                .unwrap();
            let mut inst = initialized_in(
                &m,
                &dir_arm,
                &[("integrator", integrator), ("disturbance", 1)],
                &[("q0[1]", d.joints[0].upper - 0.05)],
            );
            let push = |i: usize, t: f64| if i == 0 && t >= 0.3 { 50.0 } else { 0.0 };
            let (counts, _) = count_arm_steps(&mut inst, &m, push, true);
            assert_none(
                &format!("{robot} arm {name}, its first stop contact logged"),
                counts,
            );
        }
        let (m, dir) = robot_model(robot, "robot-trajectory", "JointTrajectory");
        let dir = dir.path().display().to_string();
        let mut inst = initialized_in(&m, &dir, &[], &[]);
        assert_none(
            &format!("{robot} JointTrajectory"),
            count_steps(&mut inst, &m, |_, _| 0.0),
        );
        // A line and a circle of the tool (1.9 s and 3.3 s: the motion covers most measured
        // steps), each step Newton from the nearest node of the path checked at
        // initialization.
        let q: Vec<(String, f64)> = cartesian_posture(robot)
            .iter()
            .enumerate()
            .map(|(i, q)| (format!("q_start[{}]", i + 1), *q))
            .collect();
        let mut reals: Vec<(&str, f64)> = q.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        reals.extend([
            ("line_offset[1]", 0.1),
            ("line_offset[2]", -0.1),
            ("line_offset[3]", 0.1),
            ("circle_center_direction[2]", -1.0),
            ("circle_center_direction[1]", 0.0),
        ]);
        for (kind, name) in [(2, "line"), (3, "circle")] {
            let mut inst = initialized_in(&m, &dir, &[("cartesian_path", kind)], &reals);
            assert_none(
                &format!("{robot} JointTrajectory, Cartesian {name}"),
                count_steps(&mut inst, &m, |_, _| 0.0),
            );
        }
    }
}

/// Start postures of the Cartesian paths, away from singularities.
fn cartesian_posture(robot: &str) -> Vec<f64> {
    use std::f64::consts::PI;
    match robot {
        "panda" => vec![
            0.0,
            -PI / 4.0,
            0.0,
            -3.0 * PI / 4.0,
            0.0,
            PI / 2.0,
            PI / 4.0,
        ],
        "puma560" => vec![0.0, -PI / 4.0, PI, 0.0, PI / 4.0, 0.0],
        _ => unreachable!(),
    }
}

/// The bytes of a saved state, asserting that asking their number (`size`) allocates nothing
/// and writing them (`serialize`, into a buffer of that size) allocates once: one buffer of the
/// exact size, no growth.
fn serialized_in_one_allocation(
    what: &str,
    size: impl FnOnce(&mut usize) -> bool,
    serialize: impl FnOnce(&mut [u8]) -> bool,
) -> Vec<u8> {
    let mut n_bytes = 0usize;
    let (n, ok) = allocations_in(|| size(&mut n_bytes));
    assert!(ok, "{what}: the size call failed");
    assert_eq!(n, 0, "{what}: the size call allocated {n} times");
    let mut bytes = vec![0u8; n_bytes];
    let (n, ok) = allocations_in(|| serialize(&mut bytes));
    assert!(ok, "{what}: serializing failed");
    assert_eq!(n, 1, "{what}: serializing allocated {n} times");
    bytes
}

/// `fmi2SerializedFMUstateSize` counts the state without writing it, and
/// `fmi2SerializeFMUstate` writes it in one allocation (see [`serialized_in_one_allocation`]);
/// the bytes restore the state.
fn assert_serialization_allocates_once(what: &str, mut inst: Inst) {
    let logged = LOGGED.with(Cell::get);
    for i in 0..3 {
        assert_eq!(inst.step_at(i as f64 * H, H), OK);
    }
    let (s, state) = inst.get_state();
    assert_eq!(s, OK, "{what}");
    let bytes = serialized_in_one_allocation(
        what,
        |size| {
            let (s, n) = inst.serialized_size(state);
            *size = n;
            s == OK
        },
        |buf| inst.serialize_into(state, buf) == OK,
    );
    let (s, back) = inst.deserialize(&bytes);
    assert_eq!(s, OK, "{what}: the bytes do not read back");
    assert_eq!(inst.set_state(back), OK, "{what}");
    assert_eq!(inst.free_state(back), OK);
    assert_eq!(inst.free_state(state), OK);
    assert_eq!(
        LOGGED.with(Cell::get),
        logged,
        "{what}: an error was logged"
    );
}

#[test]
fn a_saved_state_is_sized_without_allocating_and_serialized_in_one_allocation() {
    for id in ["SlidingModeController", "TwoLinkArm", "JointTrajectory"] {
        assert_serialization_allocates_once(id, initialized(model(id), &[], &[]));
    }
    // The largest states: the 7-joint controller and the 6-joint arm.
    let (m, dir) = robot_model("panda", "robot-controller", "SlidingModeController");
    let dir = dir.path().display().to_string();
    assert_serialization_allocates_once("Panda controller", initialized_in(&m, &dir, &[], &[]));
    let (m, dir) = robot_model("puma560", "robot-arm", "RobotArm");
    let dir = dir.path().display().to_string();
    assert_serialization_allocates_once("PUMA 560 arm", initialized_in(&m, &dir, &[], &[]));
}

#[test]
fn the_feedthrough_floor_steps_without_allocating() {
    let m = model("Feedthrough");
    let mut inst = initialized(m, &[], &[]);
    assert_none(
        "Feedthrough",
        count_steps(&mut inst, m, |i, t| i as f64 + t),
    );
}

#[test]
fn a_tunable_gain_changed_between_steps_allocates_nothing() {
    // The controller follows tunable gains set between steps (set, then step): that path
    // must not allocate either.
    let m = model("SlidingModeController");
    let mut inst = initialized(m, &[], &[]);
    let k1 = vr_of(m, "k1[1]");
    let ins = reals(m, Causality::Input);
    let u = vec![0.1; ins.len()];
    let mut total = 0;
    for k in 0..WARMUP + MEASURED {
        let t = k as f64 * H;
        let gain = 1.0 + 0.5 * (k % 2) as f64;
        let (n, s) = allocations_in(|| {
            let a = inst.set_real(&[k1], &[gain]);
            let b = inst.set_real(&ins, &u);
            let c = inst.step_at(t, H);
            (a, b, c)
        });
        assert_eq!(s, (OK, OK, OK), "step {k}");
        if k >= WARMUP {
            total += n;
        }
    }
    assert_eq!(total, 0, "allocations while changing k1[1] every step");
}

// ----- the FMI 3 face ----------------------------------------------------------------------

/// The same counts through the FMI 3 functions: `fmi3SetFloat64`, `fmi3DoStep` and
/// `fmi3GetFloat64` on whole arrays, and the controller's clocked path (`fmi3SetClock`,
/// `fmi3UpdateDiscreteStates`, `fmi3EnterStepMode`, `fmi3EnterEventMode`).
mod fmi3 {
    use super::*;
    use astsmc_fmu::fmi::v3::ffi::{
        fmi3DeserializeFMUState, fmi3DoStep, fmi3EnterEventMode, fmi3EnterInitializationMode,
        fmi3EnterStepMode, fmi3ExitInitializationMode, fmi3FreeFMUState, fmi3FreeInstance,
        fmi3GetFMUState, fmi3GetFloat64, fmi3SerializeFMUState, fmi3SerializedFMUStateSize,
        fmi3SetClock, fmi3SetFMUState, fmi3SetFloat64, fmi3SetInt64, fmi3UpdateDiscreteStates,
    };
    use astsmc_fmu::fmi3InstantiateCoSimulation;
    use astsmc_testkit::{float64s3, vr3_of};
    use fmi_sys::fmi3::*;

    const OK3: fmi3Status = fmi3Status_fmi3OK;

    /// Counts the call on the calling thread (FMI 3's logger is not variadic).
    unsafe extern "C" fn count(
        _: fmi3InstanceEnvironment,
        _: fmi3Status,
        _: fmi3String,
        _: fmi3String,
    ) {
        let _ = LOGGED.try_with(|n| n.set(n.get() + 1));
    }

    pub struct Inst3 {
        pub c: fmi3Instance,
    }

    impl Inst3 {
        /// An initialized instance (logging off) with enumerations `ints` and Float64 arrays
        /// `reals` (whole) set before initialization.
        pub fn new(
            m: &ModelEntry,
            clocked: bool,
            ints: &[(&str, i64)],
            reals: &[(&str, &[f64])],
        ) -> Inst3 {
            let name = CString::new(format!("{}-zero-alloc-3", m.identifier)).unwrap();
            let token = CString::new(m.guid()).unwrap();
            let c = fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                c"/nonexistent/".as_ptr(),
                false,
                false,
                clocked,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(count),
                None,
            );
            assert!(
                !c.is_null(),
                "{}: fmi3InstantiateCoSimulation failed",
                m.identifier
            );
            for &(n, v) in ints {
                assert_eq!(fmi3SetInt64(c, &vr3_of(m, n), 1, &v, 1), OK3, "{n} = {v}");
            }
            for &(n, v) in reals {
                assert_eq!(
                    fmi3SetFloat64(c, &vr3_of(m, n), 1, v.as_ptr(), v.len()),
                    OK3,
                    "{n}"
                );
            }
            assert_eq!(
                fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                OK3
            );
            assert_eq!(fmi3ExitInitializationMode(c), OK3);
            Inst3 { c }
        }
    }

    impl Drop for Inst3 {
        fn drop(&mut self) {
            fmi3FreeInstance(self.c);
        }
    }

    /// As [`super::assert_serialization_allocates_once`], through FMI 3: the face's tag in
    /// the owner of the frame is written, not formatted.
    pub fn assert_serialization_allocates_once3(what: &str, inst: &Inst3) {
        let logged = LOGGED.with(Cell::get);
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        for i in 0..3 {
            let t = i as f64 * H;
            let s = fmi3DoStep(
                inst.c, t, H, false, &mut ev, &mut term, &mut early, &mut last,
            );
            assert_eq!(s, OK3, "{what}");
        }
        let mut state: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(fmi3GetFMUState(inst.c, &mut state), OK3, "{what}");
        let bytes = serialized_in_one_allocation(
            what,
            |size| fmi3SerializedFMUStateSize(inst.c, state, size) == OK3,
            |buf| fmi3SerializeFMUState(inst.c, state, buf.as_mut_ptr(), buf.len()) == OK3,
        );
        let mut back: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(inst.c, bytes.as_ptr(), bytes.len(), &mut back),
            OK3,
            "{what}: the bytes do not read back"
        );
        assert_eq!(fmi3SetFMUState(inst.c, back), OK3, "{what}");
        assert_eq!(fmi3FreeFMUState(inst.c, &mut back), OK3);
        assert_eq!(fmi3FreeFMUState(inst.c, &mut state), OK3);
        assert_eq!(
            LOGGED.with(Cell::get),
            logged,
            "{what}: an error was logged"
        );
    }

    /// `count_steps` through the FMI 3 functions; with `clock`, the sample at each step is
    /// taken by the clock in Event Mode before the step.
    pub fn count_steps3(
        inst: &Inst3,
        m: &ModelEntry,
        clock: Option<u32>,
        input: impl Fn(usize, f64) -> f64,
    ) -> Counts {
        let (ins, n_in) = float64s3(m, Causality::Input);
        let (outs, n_out) = float64s3(m, Causality::Output);
        let mut u = vec![0.0; n_in];
        let mut y = vec![0.0; n_out];
        let mut counts = Counts::default();
        let logged = LOGGED.with(Cell::get);
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        let mut flags = [false; 5];
        let mut next = 0.0;
        for k in 0..WARMUP + MEASURED {
            let t = k as f64 * H;
            for (i, x) in u.iter_mut().enumerate() {
                *x = input(i, t);
            }
            let (a, s1) = allocations_in(|| {
                let tick = clock.map_or(OK3, |vr| fmi3SetClock(inst.c, &vr, 1, &true));
                match ins.is_empty() {
                    true => tick,
                    false => tick.max(fmi3SetFloat64(
                        inst.c,
                        ins.as_ptr(),
                        ins.len(),
                        u.as_ptr(),
                        n_in,
                    )),
                }
            });
            let (c, s3) = allocations_in(|| {
                fmi3GetFloat64(inst.c, outs.as_ptr(), outs.len(), y.as_mut_ptr(), n_out)
            });
            let (b, s2) = allocations_in(|| {
                let [f0, f1, f2, f3, f4] = &mut flags;
                let before = match clock {
                    Some(_) => fmi3UpdateDiscreteStates(inst.c, f0, f1, f2, f3, f4, &mut next)
                        .max(fmi3EnterStepMode(inst.c)),
                    None => OK3,
                };
                let s = fmi3DoStep(
                    inst.c, t, H, true, &mut ev, &mut term, &mut early, &mut last,
                );
                let after = clock.map_or(OK3, |_| fmi3EnterEventMode(inst.c));
                before.max(s).max(after)
            });
            assert_eq!(
                (s1, s2, s3),
                (OK3, OK3, OK3),
                "{}: step {k} at t = {t}",
                m.identifier
            );
            if k >= WARMUP {
                counts.set_real += a;
                counts.do_step += b;
                counts.get_real += c;
            }
        }
        assert!(y.iter().all(|x| x.is_finite()), "{}: {y:?}", m.identifier);
        assert_eq!(
            LOGGED.with(Cell::get),
            logged,
            "{}: the logger was called on the hot path",
            m.identifier
        );
        counts
    }
}

fn assert_none3(what: &str, c: Counts) {
    assert_eq!(
        c,
        Counts::default(),
        "{what}: allocations over {MEASURED} steady-state steps"
    );
    println!("{what}: 0 allocations in {MEASURED} x (fmi3SetFloat64, fmi3DoStep, fmi3GetFloat64)");
}

#[test]
fn every_model_steps_without_allocating_through_fmi3() {
    for id in ["JointTrajectory", "TwoLinkArm", "Feedthrough"] {
        let m = model(id);
        let inst = fmi3::Inst3::new(m, false, &[], &[]);
        assert_none3(
            &format!("{id} (FMI 3)"),
            fmi3::count_steps3(&inst, m, None, |i, t| 0.1 * (i as f64 + t).sin()),
        );
    }
}

#[test]
fn the_controller_steps_without_allocating_through_fmi3_clocked_or_not() {
    let m = model("SlidingModeController");
    let input = |i: usize, t: f64| 0.3 * (0.2 * t + i as f64).cos() + 0.05 * (7.0 * t).sin();
    let clock = astsmc_testkit::layout3(m).clock.unwrap().vr;
    for (law, name) in [
        (1, "ASTSMC"),
        (2, "ASTSMCSC"),
        (3, "ANFTSMC"),
        (4, "ANSMC"),
        (5, "CTC_PD"),
    ] {
        for clocked in [false, true] {
            let inst = fmi3::Inst3::new(
                m,
                clocked,
                &[("controller", law)],
                &[("tau_max", &[5.0, 5.0]), ("tau_min", &[-5.0, -5.0])],
            );
            assert_none3(
                &format!(
                    "SlidingModeController {name} (FMI 3{})",
                    if clocked { ", clocked" } else { "" }
                ),
                fmi3::count_steps3(&inst, m, clocked.then_some(clock), input),
            );
        }
    }
}

#[test]
fn a_saved_state_is_sized_without_allocating_and_serialized_in_one_allocation_through_fmi3() {
    for id in ["SlidingModeController", "TwoLinkArm", "JointTrajectory"] {
        let inst = fmi3::Inst3::new(model(id), false, &[], &[]);
        fmi3::assert_serialization_allocates_once3(&format!("{id} (FMI 3)"), &inst);
    }
}
