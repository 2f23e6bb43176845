//! The robot trajectory FMU's Cartesian paths, through the C functions (in-process): along a
//! line and a circle the tool frame at `q_ref` (`ee_position_ref`, `ee_rotation_ref`) follows
//! the path to 1e-9 m with its orientation held, `dq_ref` and `ddq_ref` agree with
//! differences of `q_ref` and `dq_ref`, for the PUMA 560, the Panda and the UR5; a path out
//! of reach or through a singularity fails `fmi2ExitInitializationMode` with the time and the
//! pose logged, and bad numbers with the parameter's name.

use std::sync::LazyLock;

use astsmc_testkit::inst2::{Inst2, OK};
use astsmc_testkit::{Api, Model, robot_model, vr_of};
use fmi_sys::fmi2::*;
use nalgebra::{Matrix3, Vector3};

static API: LazyLock<Api> = LazyLock::new(Api::in_process);

/// `cartesian_path`'s FMI values (the items' order in `cartesian::PathKind`).
const LINE: i32 = 2;
const CIRCLE: i32 = 3;

/// Start postures away from singularities, inside the limits.
fn posture(robot: &str) -> Vec<f64> {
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
        "ur5" => vec![0.0, -PI / 2.0, PI / 2.0, -PI / 2.0, -PI / 2.0, 0.0],
        "puma560" => vec![0.0, -PI / 4.0, PI, 0.0, PI / 4.0, 0.0],
        _ => unreachable!(),
    }
}

type Inst = Inst2<'static>;

/// An instance of `m` in `dir` with `ints` and `reals` set, at exitInitializationMode: the
/// instance and that call's status.
fn exited(
    m: &impl Model,
    dir: &str,
    ints: &[(&str, i32)],
    reals: &[(String, f64)],
) -> (Inst, fmi2Status) {
    let uri = format!("file://{dir}");
    let mut inst = Inst::with(
        &API,
        &m.guid(),
        "cartesian",
        &uri,
        false,
        Default::default(),
    )
    .unwrap_or_else(|_| panic!("{}: fmi2Instantiate failed", m.identifier()));
    assert_eq!(inst.setup(None), OK);
    for (n, v) in ints {
        assert_eq!(inst.set_integer(&[vr_of(m, n)], &[*v]), OK, "{n}");
    }
    for (n, v) in reals {
        assert_eq!(inst.set_real(&[vr_of(m, n)], &[*v]), OK, "{n}");
    }
    assert_eq!(inst.enter(), OK);
    let s = inst.exit();
    (inst, s)
}

fn vrs(m: &impl Model, base: &str, n: usize) -> Vec<u32> {
    (1..=n).map(|i| vr_of(m, &format!("{base}[{i}]"))).collect()
}

fn start_posture(robot: &str) -> Vec<(String, f64)> {
    posture(robot)
        .into_iter()
        .enumerate()
        .map(|(i, q)| (format!("q_start[{}]", i + 1), q))
        .collect()
}

fn set3(name: &str, x: [f64; 3]) -> Vec<(String, f64)> {
    (0..3)
        .map(|i| (format!("{name}[{}]", i + 1), x[i]))
        .collect()
}

const SPEED: f64 = 0.1;
const RAMP: f64 = 0.2;
const T0: f64 = 0.05;
const OFFSET: [f64; 3] = [0.04, -0.08, 0.06];
const RADIUS: f64 = 0.05;
const NORMAL: [f64; 3] = [0.0, 0.0, 1.0];
const TOWARD: [f64; 3] = [0.0, -1.0, 0.0];

/// Worst errors along a run: distance of the tool from the path (m), its orientation from the
/// start's, dq_ref against central differences of q_ref (rad/s), ddq_ref against those of
/// dq_ref (rad/s2), the largest tool speed (m/s); and the tool's displacement at the end (m).
fn run_path(robot: &str, kind: i32) -> ([f64; 5], Vector3<f64>) {
    let (m, dir) = robot_model(robot, "robot-trajectory", "JointTrajectory");
    let dir = dir.path().display().to_string();
    let n = posture(robot).len();
    let mut reals = start_posture(robot);
    reals.extend([
        ("path_speed".to_string(), SPEED),
        ("path_ramp_time".to_string(), RAMP),
        ("t_start".to_string(), T0),
        ("circle_radius".to_string(), RADIUS),
    ]);
    reals.extend(set3("line_offset", OFFSET));
    reals.extend(set3("circle_normal", NORMAL));
    reals.extend(set3("circle_center_direction", TOWARD));
    let (mut inst, s) = exited(&m, &dir, &[("cartesian_path", kind)], &reals);
    assert_eq!(s, OK, "{robot}: {}", inst.last_message());
    let (q, dq, ddq) = (
        vrs(&m, "q_ref", n),
        vrs(&m, "dq_ref", n),
        vrs(&m, "ddq_ref", n),
    );
    let (p, r) = (vrs(&m, "ee_position_ref", 3), vrs(&m, "ee_rotation_ref", 9));
    let read = |inst: &Inst, v: &[u32]| {
        let (s, x) = inst.get_real(v);
        assert_eq!(s, OK);
        x
    };
    let length = if kind == LINE {
        Vector3::from(OFFSET).norm()
    } else {
        2.0 * std::f64::consts::PI * RADIUS
    };
    let end = T0 + length / SPEED + RAMP;
    let h = 1e-4;
    let steps = ((end + 0.05) / h).ceil() as usize;
    let mut rows = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        rows.push((
            read(&inst, &q),
            read(&inst, &dq),
            read(&inst, &ddq),
            Vector3::from_column_slice(&read(&inst, &p)),
            Matrix3::from_row_slice(&read(&inst, &r)),
        ));
        if k < steps {
            assert_eq!(inst.step_at(k as f64 * h, h), OK);
        }
    }
    let (p0, r0) = (rows[0].3, rows[0].4);
    let centre = p0 + Vector3::from(TOWARD) * RADIUS;
    let mut worst = [0.0f64; 5];
    for (k, row) in rows.iter().enumerate() {
        let off = row.3 - p0;
        let dist = if kind == LINE {
            // Distance from the segment from p0 to p0 + OFFSET.
            let u = Vector3::from(OFFSET) / length;
            let s = off.dot(&u).clamp(0.0, length);
            (off - u * s).norm()
        } else {
            let radial = (row.3 - centre).norm() - RADIUS;
            radial.abs().max(off.dot(&Vector3::from(NORMAL)).abs())
        };
        worst[0] = worst[0].max(dist);
        worst[1] = worst[1].max((row.4 - r0).abs().max());
        if k > 0 && k < rows.len() - 1 {
            let (a, c) = (&rows[k - 1], &rows[k + 1]);
            for i in 0..n {
                let v = (c.0[i] - a.0[i]) / (2.0 * h);
                let acc = (c.1[i] - a.1[i]) / (2.0 * h);
                worst[2] = worst[2].max((v - row.1[i]).abs());
                worst[3] = worst[3].max((acc - row.2[i]).abs());
            }
            worst[4] = worst[4].max((c.3 - a.3).norm() / (2.0 * h));
        }
    }
    (worst, rows.last().unwrap().3 - p0)
}

#[test]
fn the_tool_follows_a_line_and_a_circle_with_consistent_joint_derivatives() {
    for robot in ["puma560", "panda", "ur5"] {
        for kind in [LINE, CIRCLE] {
            let (w, moved) = run_path(robot, kind);
            println!(
                "{robot} {}: off the path {:.1e} m, orientation {:.1e}, dq {:.1e} rad/s, ddq {:.1e} rad/s2 (h = 1e-4 s), top speed {:.6} m/s, end {:.1e} m",
                if kind == LINE { "line" } else { "circle" },
                w[0],
                w[1],
                w[2],
                w[3],
                w[4],
                if kind == LINE {
                    (moved - Vector3::from(OFFSET)).norm()
                } else {
                    moved.norm()
                }
            );
            assert!(w[0] < 1e-9 && w[1] < 1e-9, "{robot} {kind}: {w:?}");
            // Central differences at h = 1e-4 s are off by h^2/6 times the next derivative
            // (hundreds of rad/s3 and rad/s4 at the ramps): 1e-6 and 1e-4 at worst; a ddq_ref
            // without its J' q' term would be off by 1e-2 to 1.
            assert!(w[2] < 1e-5 && w[3] < 1e-3, "{robot} {kind}: {w:?}");
            // The cruising speed is reached (a central difference over 0.2 ms reads it
            // to 1e-6) and never exceeded.
            assert!(
                (w[4] - SPEED).abs() < 1e-6,
                "{robot} {kind}: top speed {}",
                w[4]
            );
            // The line ends at its offset, the full circle where it began.
            let end_error = if kind == LINE {
                (moved - Vector3::from(OFFSET)).norm()
            } else {
                moved.norm()
            };
            assert!(end_error < 1e-9, "{robot} {kind}: {moved:?}");
        }
    }
}

#[test]
fn a_path_out_of_reach_or_with_bad_numbers_fails_exit_initialization_with_the_reason() {
    let (m, dir) = robot_model("ur5", "robot-trajectory", "JointTrajectory");
    let dir = dir.path().display().to_string();
    // Along +x the wrist passes over the base axis: the shoulder singularity.
    let far = set3("line_offset", [3.0, 0.0, 0.0]);
    /// The path, the parameters set beside the start posture, the words of the reason.
    type Case = (i32, Vec<(String, f64)>, Vec<&'static str>);
    let cases: Vec<Case> = vec![
        (
            LINE,
            far.clone(),
            vec!["refused at t = ", "tool position (", "singularity"],
        ),
        (
            LINE,
            // Away from the base: beyond the reach (the singularity check off, else the
            // stretched elbow's singularity comes first).
            [
                set3("line_offset", [-3.0, 0.0, 0.0]),
                vec![("min_manipulability".to_string(), 0.0)],
            ]
            .concat(),
            vec!["refused at t = ", "tool position (", "leaves the workspace"],
        ),
        (
            LINE,
            vec![("path_speed".to_string(), 0.0)],
            vec!["path_speed = 0 m/s"],
        ),
        (
            LINE,
            vec![("path_speed".to_string(), -0.2)],
            vec!["path_speed = -0.2 m/s"],
        ),
        (
            CIRCLE,
            vec![("circle_radius".to_string(), 0.0)],
            vec!["circle_radius = 0 m"],
        ),
        (
            CIRCLE,
            vec![("circle_radius".to_string(), -0.1)],
            vec!["circle_radius = -0.1 m"],
        ),
        (
            CIRCLE,
            set3("circle_center_direction", [0.0, 0.0, 1.0]),
            vec!["circle_center_direction", "not parallel"],
        ),
    ];
    for (kind, extra, words) in cases {
        let reals = [start_posture("ur5"), extra].concat();
        let (inst, s) = exited(&m, &dir, &[("cartesian_path", kind)], &reals);
        assert_eq!(s, fmi2Status_fmi2Error, "{words:?}");
        assert!(
            inst.logged_error(0, &["fmi2ExitInitializationMode"]),
            "{words:?}: {}",
            inst.last_message()
        );
        assert!(
            inst.logged_error(0, &words),
            "{words:?}: {}",
            inst.last_message()
        );
        println!("{}", inst.last_message());
    }
    // The joint profile is untouched by the Cartesian parameters while none is selected.
    let (inst, s) = exited(&m, &dir, &[], &[("path_speed".to_string(), -1.0)]);
    assert_eq!(s, OK, "{}", inst.last_message());
}

#[test]
fn a_saved_state_continues_the_path_bit_for_bit_also_deserialized_into_another_instance() {
    let (m, dir) = robot_model("ur5", "robot-trajectory", "JointTrajectory");
    let dir = dir.path().display().to_string();
    let mut reals = start_posture("ur5");
    reals.extend(set3("circle_center_direction", TOWARD));
    let outs: Vec<u32> = [
        vrs(&m, "q_ref", 6),
        vrs(&m, "dq_ref", 6),
        vrs(&m, "ddq_ref", 6),
        vrs(&m, "ee_position_ref", 3),
    ]
    .concat();
    let h = 1e-3;
    let steps = |inst: &mut Inst, from: usize| -> Vec<Vec<f64>> {
        (from..from + 100)
            .map(|k| {
                assert_eq!(inst.step_at(k as f64 * h, h), OK);
                let (s, y) = inst.get_real(&outs);
                assert_eq!(s, OK);
                y
            })
            .collect()
    };
    let (mut a, s) = exited(&m, &dir, &[("cartesian_path", CIRCLE)], &reals);
    assert_eq!(s, OK, "{}", a.last_message());
    steps(&mut a, 0);
    let (s, saved) = a.get_state();
    assert_eq!(s, OK);
    let bytes = a.state_bytes(saved).expect("serialize");
    let first = steps(&mut a, 100);
    assert_eq!(a.set_state(saved), OK);
    assert_eq!(first, steps(&mut a, 100), "restored");
    // Another instance, initialized with its defaults (no Cartesian path).
    let (mut b, s) = exited(&m, &dir, &[], &[]);
    assert_eq!(s, OK);
    let (s, restored) = b.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(restored), OK);
    assert_eq!(
        first,
        steps(&mut b, 100),
        "deserialized into another instance"
    );
    // The tool moved along the circle meanwhile: not vacuous.
    assert!(first[0][18..21] != first[99][18..21]);
}
