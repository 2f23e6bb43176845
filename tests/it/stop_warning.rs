//! The robot plant FMU logs the first joint-stop contact of a run as a warning, once, through
//! the C functions (in-process, the test kit's recording logger); after a reset, the next run
//! warns again. That the warning allocates nothing is in [`crate::zero_alloc`].

use std::sync::LazyLock;

use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::{Api, robot_model, vr_of};
use fmi_sys::fmi2::*;

static API: LazyLock<Api> = LazyLock::new(Api::in_process);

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
