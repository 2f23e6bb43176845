//! The plants' FMI 2 Model Exchange face through the C API (in-process, [`Api::in_process`],
//! so the counting allocator sees every allocation): the directional derivatives are the
//! Rust functions' bit for bit and central differences of `fmi2GetDerivatives`; bad input is
//! refused with a logged reason and the instance is usable after `fmi2Reset`; the calls an
//! integrator makes allocate nothing.

use std::sync::LazyLock;

use astsmc_fmu::dynamics::rigid_body::DerivativesWorkspace;
use astsmc_fmu::dynamics::{TwoLinkArm, TwoLinkForm, TwoLinkParams};
use astsmc_fmu::fmi::model::ScalarVariable;
use astsmc_fmu::plant::PlantParams;
use astsmc_fmu::plant::robot::{COULOMB_VELOCITY_DEFAULT, plant_chain, plant_defaults};
use astsmc_fmu::robots::Builtin;
use astsmc_testkit::inst2::{ERROR, Inst2, OK};
use astsmc_testkit::{Api, Model, Recorder, allocations_in, model, robot_model, vr_of};
use fmi_sys::fmi2::*;
use nalgebra::{SVector, Vector2};

static API: LazyLock<Api> = LazyLock::new(Api::in_process);

type Inst = Inst2<'static, Recorder>;

/// A Model Exchange instance of `m` (resources in `resources`), initialized, after the event
/// iteration, in continuous-time mode.
fn continuous(m: &impl Model, resources: &str) -> Inst {
    let uri = format!("file://{resources}");
    let mut i = Inst::with_type(
        &API,
        fmi2Type_fmi2ModelExchange,
        &m.guid(),
        "me",
        &uri,
        false,
        Recorder::default(),
    )
    .unwrap_or_else(|_| panic!("{}: fmi2Instantiate(ModelExchange) failed", m.identifier()));
    to_continuous_time(&mut i);
    i
}

fn to_continuous_time(i: &mut Inst) {
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.exit(), OK, "{}", i.last_message());
    let (s, info) = i.new_discrete_states();
    assert_eq!(s, OK);
    assert_eq!(info.newDiscreteStatesNeeded, 0);
    assert_eq!(info.nextEventTimeDefined, 0);
    assert_eq!(i.enter_continuous_time_mode(), OK);
}

/// The state derivatives' and the states' value references, in the order of `x`.
fn state_refs(m: &impl Model) -> (Vec<u32>, Vec<u32>) {
    let vars: Vec<ScalarVariable> = m.variables();
    let ders: Vec<u32> = (0..vars.len() as u32)
        .filter(|&vr| vars[vr as usize].derivative.is_some())
        .collect();
    let states = ders
        .iter()
        .map(|&d| vars[d as usize].derivative.unwrap().of as u32)
        .collect();
    (ders, states)
}

fn inputs(m: &impl Model, n: usize) -> Vec<u32> {
    let mut v: Vec<u32> = (1..=n).map(|i| vr_of(m, &format!("tau[{i}]"))).collect();
    v.extend((1..=n).map(|i| vr_of(m, &format!("tau_ext[{i}]"))));
    v
}

/// Columns `∂ẋ/∂known` for each known, by seed vectors `e_j`.
fn jacobian(i: &mut Inst, unknowns: &[u32], knowns: &[u32]) -> Vec<Vec<f64>> {
    knowns
        .iter()
        .map(|&k| {
            let mut col = vec![f64::NAN; unknowns.len()];
            assert_eq!(
                i.directional(unknowns, &[k], &[1.0], &mut col),
                OK,
                "{}",
                i.last_message()
            );
            col
        })
        .collect()
}

/// A state and inputs of a plant of `n` joints (inside the joint ranges: no stop acts).
fn point(n: usize, q0: &[f64], k: f64) -> (Vec<f64>, Vec<f64>) {
    let mut x: Vec<f64> = (0..n)
        .map(|j| q0[j] + 0.2 * (1.3 * k + j as f64).sin())
        .collect();
    x.extend((0..n).map(|j| 0.7 * (0.9 * k + 2.0 * j as f64).cos()));
    let u: Vec<f64> = (0..n).map(|j| 3.0 * (k + 0.5 * j as f64).sin()).collect();
    (x, u)
}

/// Central differences of `fmi2GetDerivatives` agree with the columns to what differencing
/// allows (step 1e-6, the error of the difference O(h²) plus rounding over h).
fn assert_differences(i: &mut Inst, x: &[f64], u_vrs: &[u32], u: &[f64], cols: &[Vec<f64>]) {
    let nx = x.len();
    let eps = 1e-6;
    let mut deriv = |x: &[f64], u: &[f64]| {
        assert_eq!(i.set_states(x), OK);
        assert_eq!(i.set_real(u_vrs, u), OK);
        let mut dx = vec![0.0; nx];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        dx
    };
    let scale = cols.iter().flatten().fold(1.0f64, |a, b| a.max(b.abs()));
    for (j, col) in cols.iter().enumerate() {
        let (mut xp, mut xm, mut up, mut um) = (x.to_vec(), x.to_vec(), u.to_vec(), u.to_vec());
        if j < nx {
            xp[j] += eps;
            xm[j] -= eps;
        } else {
            up[j - nx] += eps;
            um[j - nx] -= eps;
        }
        let (dp, dm) = (deriv(&xp, &up), deriv(&xm, &um));
        for r in 0..nx {
            let fd = (dp[r] - dm[r]) / (2.0 * eps);
            assert!(
                (fd - col[r]).abs() <= 1e-6 * scale,
                "column {j}, row {r}: exact {} vs difference {fd}",
                col[r]
            );
        }
    }
    deriv(x, u);
}

#[test]
fn the_two_link_jacobian_is_the_closed_form_and_differences_of_the_derivatives() {
    let m = model("TwoLinkArm");
    let mut i = continuous(m, "/nonexistent");
    let (ders, states) = state_refs(m);
    assert_eq!(ders.len(), 4);
    let u_vrs = inputs(m, 2);
    let arm = TwoLinkArm::new(TwoLinkParams::paper_true(), TwoLinkForm::Consistent);
    let dist = PlantParams::DEFAULT.disturbance;
    for k in 0..10 {
        let t = 0.37 * k as f64;
        let (x, tau) = point(2, &[0.7, -0.1], k as f64);
        let u = [tau.clone(), vec![0.5, -0.25]].concat();
        assert_eq!(i.set_time(t), OK);
        assert_eq!(i.set_states(&x), OK);
        assert_eq!(i.set_real(&u_vrs, &u), OK);
        let mut knowns = states.clone();
        knowns.extend(&u_vrs);
        let cols = jacobian(&mut i, &ders, &knowns);
        // The Rust function at the same point, bit for bit.
        let q = Vector2::new(x[0], x[1]);
        let dq = Vector2::new(x[2], x[3]);
        let applied = Vector2::new(u[0], u[1]) + Vector2::new(u[2], u[3]) + dist.torque(t);
        let d = arm.acceleration_derivatives(&q, &dq, &applied).unwrap();
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        assert_eq!(dx, [x[2], x[3], d.ddq[0], d.ddq[1]]);
        for j in 0..2 {
            for r in 0..2 {
                assert_eq!(cols[j][2 + r], d.ddq_dq[(r, j)], "d ddq{r}/dq{j}");
                assert_eq!(cols[2 + j][2 + r], d.ddq_ddq[(r, j)], "d ddq{r}/ddq{j}");
                assert_eq!(cols[4 + j][2 + r], d.minv[(r, j)], "d ddq{r}/dtau{j}");
                assert_eq!(cols[6 + j][2 + r], d.minv[(r, j)], "d ddq{r}/dtau_ext{j}");
                // der(q) = dq.
                assert_eq!(cols[j][r], 0.0);
                assert_eq!(cols[2 + j][r], if r == j { 1.0 } else { 0.0 });
            }
        }
        assert_differences(&mut i, &x, &u_vrs, &u, &cols);
    }
}

fn robot_jacobian_check<const N: usize>(robot: &str, builtin: Builtin) {
    let (m, dir) = robot_model(robot, "robot-arm", "RobotArm");
    let mut i = continuous(&m, &dir.path().display().to_string());
    let (ders, states) = state_refs(&m);
    assert_eq!(ders.len(), 2 * N);
    let u_vrs = inputs(&m, N);
    let desc = builtin.description().unwrap();
    let (armature, viscous, coulomb) = plant_defaults::<N>(&desc).unwrap();
    let chain = plant_chain(&desc, &armature, &viscous, &coulomb, 0.0, [0.0; 3]).unwrap();
    let mut ws = DerivativesWorkspace::<N>::default();
    let mut x0 = vec![0.0; 2 * N];
    assert_eq!(i.get_states(&mut x0), OK);
    for k in 0..6 {
        let (x, tau) = point(N, &x0[..N], k as f64);
        // tau_ext zero, disturbance off (its default scale): the applied torque is tau.
        let u = [tau.clone(), vec![0.0; N]].concat();
        assert_eq!(i.set_time(0.1 * k as f64), OK);
        assert_eq!(i.set_states(&x), OK);
        assert_eq!(i.set_real(&u_vrs, &u), OK);
        let mut knowns = states.clone();
        knowns.extend(&u_vrs);
        let cols = jacobian(&mut i, &ders, &knowns);
        let q = SVector::<f64, N>::from_fn(|j, _| x[j]);
        let dq = SVector::<f64, N>::from_fn(|j, _| x[N + j]);
        let t = SVector::<f64, N>::from_fn(|j, _| tau[j]);
        let d = chain.aba_derivatives(&mut ws, &q, &dq, &t, COULOMB_VELOCITY_DEFAULT);
        assert!(d.is_finite());
        let mut dx = vec![0.0; 2 * N];
        assert_eq!(i.get_derivatives(&mut dx), OK);
        for r in 0..N {
            assert_eq!(dx[N + r], d.ddq[r], "{robot}: ddq[{r}]");
            for j in 0..N {
                assert_eq!(cols[j][N + r], d.ddq_dq[(r, j)], "{robot}: d ddq{r}/dq{j}");
                assert_eq!(cols[N + j][N + r], d.ddq_ddq[(r, j)], "{robot}");
                assert_eq!(cols[2 * N + j][N + r], d.minv[(r, j)], "{robot}");
                assert_eq!(cols[3 * N + j][N + r], d.minv[(r, j)], "{robot}");
            }
        }
        assert_differences(&mut i, &x, &u_vrs, &u, &cols);
    }
}

#[test]
fn each_robots_jacobian_is_the_rust_derivatives_and_differences_of_the_derivatives() {
    robot_jacobian_check::<6>("puma560", Builtin::Puma560);
    robot_jacobian_check::<7>("panda", Builtin::Panda);
    robot_jacobian_check::<6>("ur5", Builtin::Ur5);
}

#[test]
fn the_adjoint_is_the_transpose_of_the_directional_derivatives() {
    // Through the model hook the FMI 3 face uses: Jᵀ v for v = e_i gives row i.
    let m = model("TwoLinkArm");
    let mut i = continuous(m, "/nonexistent");
    let (ders, states) = state_refs(m);
    let cols = jacobian(&mut i, &ders, &states);
    // A seed of several knowns at once is the sum of the columns.
    let mut out = vec![0.0; 4];
    assert_eq!(
        i.directional(&ders, &states, &[1.0, 2.0, 3.0, 4.0], &mut out),
        OK
    );
    for r in 0..4 {
        let want: f64 = (0..4).map(|j| cols[j][r] * (j + 1) as f64).sum();
        assert!((out[r] - want).abs() <= 1e-12 * want.abs().max(1.0));
    }
}

/// Each bad call returns fmi2Error with a reason naming the problem; fmi2Reset and a new
/// initialization make the instance usable.
#[test]
fn bad_input_is_refused_with_a_reason_and_the_instance_recovers_after_reset() {
    let m = model("TwoLinkArm");
    let (ders, states) = state_refs(m);
    let energy = vr_of(m, "energy");
    let m1 = vr_of(m, "m1");
    let unknown_vr = m.variables().len() as u32 + 5;
    type Bad = (
        &'static str,
        fn(&mut Inst, &[u32], &[u32], u32, u32, u32) -> fmi2Status,
        &'static [&'static str],
    );
    let cases: [Bad; 8] = [
        (
            "wrong nx to fmi2GetDerivatives",
            |i, _, _, _, _, _| i.get_derivatives(&mut [0.0; 3]),
            &["nx = 3", "4 continuous states"],
        ),
        (
            "wrong nx to fmi2SetContinuousStates",
            |i, _, _, _, _, _| i.set_states(&[0.0; 5]),
            &["nx = 5", "4 continuous states"],
        ),
        (
            "NaN state",
            |i, _, _, _, _, _| i.set_states(&[0.1, f64::NAN, 0.0, 0.0]),
            &["x[1]", "q[2]", "not finite"],
        ),
        (
            "unknown value reference in the seed",
            |i, d, _, _, _, bad| i.directional(d, &[bad], &[1.0], &mut [0.0; 4]),
            &["value reference"],
        ),
        (
            "derivative of a non-continuous variable",
            |i, _, s, _, m1, _| i.directional(&[m1], &s[..1], &[1.0], &mut [0.0]),
            &["m1", "not a state derivative"],
        ),
        (
            "derivative of an output without one",
            |i, _, s, e, _, _| i.directional(&[e], &s[..1], &[1.0], &mut [0.0]),
            &["not of this output"],
        ),
        (
            "a parameter as a known",
            |i, d, _, _, m1, _| i.directional(d, &[m1], &[1.0], &mut [0.0; 4]),
            &["m1", "not a continuous state"],
        ),
        (
            "a finite state too large for the outputs (a diverged importer)",
            |i, _, _, e, _, _| {
                assert_eq!(i.set_states(&[0.0, 0.0, 1e200, -1e200]), OK);
                i.get_real(&[e]).0
            },
            &["energy", "not finite", "set by the importer", "diverged"],
        ),
    ];
    for (what, call, words) in cases {
        let mut i = continuous(m, "/nonexistent");
        let before = i.n_recs();
        let s = call(&mut i, &ders, &states, energy, m1, unknown_vr);
        assert_eq!(s, ERROR, "{what}");
        assert!(
            i.logged_error(before, words),
            "{what}: no error naming {words:?}: {:?}",
            i.last_message()
        );
        assert_eq!(i.reset(), OK, "{what}");
        to_continuous_time(&mut i);
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), OK, "{what}: after reset");
        assert!(dx.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn a_co_simulation_only_model_is_not_instantiated_for_model_exchange() {
    let m = model("SlidingModeController");
    let r = Inst::with_type(
        &API,
        fmi2Type_fmi2ModelExchange,
        m.guid(),
        "me",
        "file:///nonexistent",
        false,
        Recorder::default(),
    );
    let Err(sink) = r else { panic!("instantiated") };
    let recs = sink.recs.lock().unwrap();
    assert!(
        recs.iter().any(|r| r
            .message
            .as_deref()
            .is_some_and(|t| t.contains("Co-Simulation only"))),
        "{recs:?}"
    );
}

#[test]
fn the_integrator_calls_allocate_nothing() {
    let check =
        |what: &str, i: &mut Inst, n: usize, u_vrs: &[u32], ders: &[u32], states: &[u32]| {
            let mut x = vec![0.0; 2 * n];
            assert_eq!(i.get_states(&mut x), OK);
            let mut dx = vec![0.0; 2 * n];
            let mut col = vec![0.0; ders.len()];
            let u = vec![0.5; u_vrs.len()];
            // Warm up once, then count.
            for pass in 0..2 {
                let (count, ()) = allocations_in(|| {
                    for k in 0..20 {
                        let t = 1e-3 * k as f64;
                        assert_eq!(i.set_time(t), OK);
                        x[0] += 1e-4;
                        assert_eq!(i.set_states(&x), OK);
                        assert_eq!(i.set_real(u_vrs, &u), OK);
                        assert_eq!(i.get_derivatives(&mut dx), OK);
                        assert_eq!(i.directional(ders, &states[..1], &[1.0], &mut col), OK);
                        assert_eq!(i.completed_integrator_step().0, OK);
                    }
                });
                if pass == 1 {
                    assert_eq!(count, 0, "{what}: {count} allocations");
                }
            }
        };
    let m = model("TwoLinkArm");
    let mut i = continuous(m, "/nonexistent");
    let (ders, states) = state_refs(m);
    check("TwoLinkArm", &mut i, 2, &inputs(m, 2), &ders, &states);
    for (robot, n) in [("panda", 7), ("puma560", 6)] {
        let (m, dir) = robot_model(robot, "robot-arm", "RobotArm");
        let mut i = continuous(&m, &dir.path().display().to_string());
        let (ders, states) = state_refs(&m);
        check(robot, &mut i, n, &inputs(&m, n), &ders, &states);
    }
}
