//! The robot plant FMU logs the first joint-stop contact of a run as a warning, once, through
//! the C functions (in-process, the test kit's recording logger); after a reset, the next run
//! warns again. Under Model Exchange (FMI 2 and 3) the importer's accepted integrator step
//! (`CompletedIntegratorStep`) is where the contact is found and warned about. That the
//! warning allocates nothing is in [`crate::zero_alloc`].

use std::sync::LazyLock;

use astsmc_fmu::fmi::v3::variables::Layout3;
use astsmc_testkit::dist3::Api3;
use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::inst3::{Inst3, OK as OK3};
use astsmc_testkit::{Api, robot_model, vr_of};
use fmi_sys::fmi2::*;
use fmi_sys::fmi3::fmi3Status_fmi3Warning;

static API: LazyLock<Api> = LazyLock::new(Api::in_process);
static API3: LazyLock<Api3> = LazyLock::new(Api3::in_process);

/// The bouncing joint's run under Model Exchange, as an importer's fixed-step integrator
/// takes it (semi-implicit Euler, 0.1 ms, 2.5 s: joint 1 meets its upper stop at once and
/// its lower one about 2 s later). `accept(t, x, dx)` sets the time and the state, completes
/// the step and evaluates the derivatives into `dx`; the first call, at t = 0, starts.
fn euler_run(x: &mut [f64], mut accept: impl FnMut(f64, &[f64], &mut [f64])) {
    let (h, steps, n) = (1e-4, 25_000, x.len() / 2);
    let mut dx = vec![0.0; x.len()];
    accept(0.0, x, &mut dx);
    for k in 0..steps {
        for j in 0..n {
            x[n + j] += h * dx[n + j];
            x[j] += h * x[n + j];
        }
        accept((k + 1) as f64 * h, x, &mut dx);
    }
}

fn assert_one_contact_warning(contacts: i64, warnings: &[String]) {
    println!("{contacts} contacts; warnings: {warnings:?}");
    assert!(contacts >= 2, "{contacts}");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .contains("first joint-stop contact of the run: joint 1 reached its upper limit"),
        "{}",
        warnings[0]
    );
}

#[test]
fn under_model_exchange_the_first_stop_contact_is_warned_at_the_accepted_step() {
    let (m, dir) = robot_model("panda", "robot-arm", "RobotArm");
    let d = astsmc_fmu::robots::Builtin::Panda.description().unwrap();
    let uri = format!("file://{}", dir.path().display());
    let mut i = Inst2::with_type(
        &API,
        fmi2Type_fmi2ModelExchange,
        &m.guid(),
        "stops-me",
        &uri,
        false,
        Default::default(),
    )
    .unwrap_or_else(|_| panic!("fmi2Instantiate (Model Exchange) failed"));
    assert_eq!(i.setup(None), OK);
    for (n, v) in [
        ("q0[1]", d.joints[0].upper - 0.01),
        ("dq0[1]", 3.0),
        ("limit_damping[1]", 0.0),
        ("viscous[1]", 0.0),
        ("coulomb[1]", 0.0),
    ] {
        assert_eq!(i.set_real(&[vr_of(&m, n)], &[v]), OK);
    }
    assert_eq!(i.set_integer(&[vr_of(&m, "disturbance")], &[1]), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.exit(), OK, "{}", i.last_message());
    assert_eq!(i.new_discrete_states().0, OK);
    assert_eq!(i.enter_continuous_time_mode(), OK);
    let mut x = vec![0.0; 14];
    assert_eq!(i.get_states(&mut x), OK);
    euler_run(&mut x, |t, x, dx| {
        assert_eq!(i.set_time(t), OK);
        assert_eq!(i.set_states(x), OK);
        assert_eq!(i.completed_integrator_step().0, OK);
        assert_eq!(i.get_derivatives(dx), OK, "{}", i.last_message());
    });
    let (s, contacts) = i.get_integer(&[vr_of(&m, "limit_contacts")]);
    assert_eq!(s, OK);
    let warnings: Vec<String> = i
        .recs()
        .iter()
        .filter(|r| r.status == fmi2Status_fmi2Warning)
        .filter_map(|r| r.message.clone())
        .collect();
    assert_one_contact_warning(contacts[0].into(), &warnings);
}

#[test]
fn under_fmi3_model_exchange_the_first_stop_contact_is_warned_at_the_accepted_step() {
    let (m, dir) = robot_model("panda", "robot-arm", "RobotArm");
    let d = astsmc_fmu::robots::Builtin::Panda.description().unwrap();
    let layout = Layout3::new(m.declarations).unwrap();
    let vr = |n: &str| layout.variables.iter().find(|v| v.name() == n).unwrap().vr;
    let mut i = Inst3::new_me(
        &API3,
        &m.guid(),
        "stops-me3",
        &format!("{}/", dir.path().display()),
    )
    .unwrap_or_else(|_| panic!("fmi3InstantiateModelExchange failed"));
    let (s, mut q0) = i.get_f64(&[vr("q0")], 7);
    assert_eq!(s, OK3);
    q0[0] = d.joints[0].upper - 0.01;
    let mut dq0 = [0.0; 7];
    dq0[0] = 3.0;
    assert_eq!(
        i.set_f64(&[vr("q0"), vr("dq0")], &[q0, dq0.to_vec()].concat()),
        OK3
    );
    for name in ["limit_damping", "viscous", "coulomb"] {
        let (s, mut v) = i.get_f64(&[vr(name)], 7);
        assert_eq!(s, OK3);
        v[0] = 0.0;
        assert_eq!(i.set_f64(&[vr(name)], &v), OK3);
    }
    assert_eq!(i.set_i64(&[vr("disturbance")], &[1]), OK3);
    assert_eq!(i.enter_init(0.0, None), OK3);
    assert_eq!(i.exit_init(), OK3, "{}", i.last_message());
    assert_eq!(i.update().0, OK3);
    assert_eq!(i.enter_continuous_time_mode(), OK3);
    let mut x = vec![0.0; 14];
    assert_eq!(i.get_states(&mut x), OK3);
    euler_run(&mut x, |t, x, dx| {
        assert_eq!(i.set_time(t), OK3);
        assert_eq!(i.set_states(x), OK3);
        assert_eq!(i.completed_integrator_step().0, OK3);
        assert_eq!(i.get_derivatives(dx), OK3, "{}", i.last_message());
    });
    let (s, contacts) = i.get_i32(&[vr("limit_contacts")], 1);
    assert_eq!(s, OK3);
    let warnings: Vec<String> = i
        .records()
        .iter()
        .filter(|r| r.status == fmi3Status_fmi3Warning)
        .filter_map(|r| r.message.clone())
        .collect();
    assert_one_contact_warning(contacts[0].into(), &warnings);
}
#[test]
fn the_plant_logs_the_first_stop_contact_of_a_run_once_as_a_warning() {
    let (m, dir) = robot_model("panda", "robot-arm", "RobotArm");
    let dir = dir.path().display().to_string();
    let d = astsmc_fmu::robots::Builtin::Panda.description().unwrap();
    // Joint 1 (about the vertical) at 3 rad/s towards its upper stop, 10 mrad away, without
    // damping or friction: it bounces off it, crosses its range and meets the lower stop.
    let reals = vec![
        ("q0[1]".to_string(), d.joints[0].upper - 0.01),
        ("dq0[1]".to_string(), 3.0),
        ("limit_damping[1]".to_string(), 0.0),
        ("viscous[1]".to_string(), 0.0),
        ("coulomb[1]".to_string(), 0.0),
    ];
    let uri = format!("file://{dir}");
    let mut inst = Inst2::with(&API, &m.guid(), "stops", &uri, false, Default::default())
        .unwrap_or_else(|_| panic!("fmi2Instantiate failed"));
    assert_eq!(inst.setup(None), OK);
    for (n, v) in &reals {
        assert_eq!(inst.set_real(&[vr_of(&m, n)], &[*v]), OK);
    }
    assert_eq!(inst.set_integer(&[vr_of(&m, "disturbance")], &[1]), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK, "{}", inst.last_message());
    let h = 1e-2;
    for k in 0..300 {
        assert_eq!(inst.step_at(k as f64 * h, h), OK, "{}", inst.last_message());
    }
    let (s, contacts) = inst.get_integer(&[vr_of(&m, "limit_contacts")]);
    assert_eq!(s, OK);
    let warnings: Vec<String> = inst
        .recs()
        .iter()
        .filter(|r| r.status == fmi2Status_fmi2Warning)
        .filter_map(|r| {
            assert_eq!(r.category.as_deref(), Some("logStatusWarning"));
            r.message.clone()
        })
        .collect();
    println!("{} contacts; warnings: {warnings:?}", contacts[0]);
    assert!(contacts[0] >= 2, "{contacts:?}");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .contains("first joint-stop contact of the run: joint 1 reached its upper limit"),
        "{}",
        warnings[0]
    );
    inst.log_is_well_formed().unwrap();
    // After a reset the next run warns again, once.
    assert_eq!(inst.reset(), OK);
    let before = inst.n_recs();
    assert_eq!(inst.setup(None), OK);
    for (n, v) in &reals {
        assert_eq!(inst.set_real(&[vr_of(&m, n)], &[*v]), OK);
    }
    assert_eq!(inst.set_integer(&[vr_of(&m, "disturbance")], &[1]), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK);
    inst.t = 0.0;
    for k in 0..300 {
        assert_eq!(inst.step_at(k as f64 * h, h), OK);
    }
    let again = inst.recs()[before..]
        .iter()
        .filter(|r| r.status == fmi2Status_fmi2Warning)
        .count();
    assert_eq!(again, 1);
}
