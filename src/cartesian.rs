//! Task-space references: the tool follows a Cartesian path (a straight line or a circle in the
//! base frame) with its orientation held, at a given speed, from a start posture; inverse
//! kinematics gives the joint reference `q`, `q̇`, `q̈`.
//!
//! The joint reference is the solution of N equations in N unknowns, the tool's pose and, for
//! an arm with more than 6 joints, the self-motion frozen at the start (the extended
//! Jacobian):
//!
//! ```text
//!     p(q) = p_d(t),   R(q) = R_0,   Cᵀ (q − q_0) = 0
//!     J_e(q) = [J(q); Cᵀ]     (J: the 6×N geometric Jacobian; C: N×(N−6), orthonormal,
//!                              spanning the null space of J(q_0))
//!     q̇ = J_e⁻¹ [ṗ_d; 0; 0]
//!     q̈ = J_e⁻¹ [p̈_d − (J̇ q̇)_lin; −(J̇ q̇)_ang; 0]
//! ```
//!
//! For 6 joints `J_e = J` and these are `q̇ = J⁻¹ ẋ`, `q̈ = J⁻¹ (ẍ − J̇ q̇)`. For 7 or 8
//! joints `J_e⁻¹ [ẋ; 0]` is the generalised inverse of J whose joint velocities stay
//! orthogonal to the start posture's self-motion: at `q_0` it is `J⁺ ẋ` (the minimum-norm
//! velocity), and `q̈` is the exact derivative of `q̇` (the constraint is linear), so `q`,
//! `q̇`, `q̈` are consistent with each other along the whole path, which the pseudo-inverse
//! `J⁺(q)` at every posture is not (its derivative has a null-space term).
//!
//! The whole path is solved at construction on a grid (Newton, each node warm-started from
//! the one before) and refused, with the time and the pose, if a node is out of reach (Newton
//! does not converge), near a singularity (`|det J_e|` below a threshold) or outside the
//! joint limits. At run time the reference at any time is Newton from the nearest node: a
//! function of the time alone, whatever the step size or the order of the calls, and no
//! allocation.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::dynamics::rigid_body::{Chain, Se3, Workspace};

/// The shape of a Cartesian path, in the base frame, from the tool's start position `p_0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathShape {
    /// From `p_0` to `p_0 + offset` (m).
    Line { offset: [f64; 3] },
    /// Of `radius` (m) in the plane through `p_0` normal to `normal`, about the centre at
    /// `radius` from `p_0` in the direction of `toward` projected on that plane,
    /// counter-clockwise about `normal` (right hand), `turns` times round.
    Circle {
        radius: f64,
        normal: [f64; 3],
        toward: [f64; 3],
        turns: f64,
    },
}

crate::choice_enum! {
    /// Which Cartesian path, if any, the reference follows.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum PathKind {
        None => ("none", "no Cartesian path: the joint-space profile"),
        Line => (
            "line",
            "the tool moves along a straight line from its pose at q_start by line_offset, orientation held"
        ),
        Circle => (
            "circle",
            "the tool goes round a circle of circle_radius through its pose at q_start, orientation held"
        ),
    }
}

/// Everything that defines a Cartesian reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSpec<const N: usize> {
    pub shape: PathShape,
    /// The start posture (rad, m): the tool's start pose is its pose there, held before
    /// `t_start`.
    pub q_start: [f64; N],
    /// Cruising speed along the path, m/s (> 0).
    pub speed: f64,
    /// Duration of the smooth start and of the smooth stop, s (> 0).
    pub ramp_time: f64,
    /// When the motion starts, s.
    pub t_start: f64,
    /// Newton stops when the position error (m) and the orientation error (rad) are both
    /// at most this (> 0).
    pub tolerance: f64,
    /// Newton iterations allowed per solve (≥ 1).
    pub max_iterations: u32,
    /// Smallest `|det J_e|` allowed along the path (≥ 0).
    pub min_manipulability: f64,
}

/// The grid of the check at construction: at most this time between nodes, s ...
pub const GRID_MAX_DT: f64 = 1e-3;
/// ... and at most this distance along the path, m.
pub const GRID_MAX_DS: f64 = 1e-3;
/// More nodes than this are refused (a path of more than 200 s at 1 ms; 12.8 MB at 8 joints).
pub const GRID_MAX_NODES: usize = 200_000;

/// The desired tool position and its first two time derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    pub p: Vector3<f64>,
    pub dp: Vector3<f64>,
    pub ddp: Vector3<f64>,
}

/// One solve: the joint reference and what it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution<const N: usize> {
    pub q: SVector<f64, N>,
    pub dq: SVector<f64, N>,
    pub ddq: SVector<f64, N>,
    /// Newton iterations (updates of q) taken.
    pub iterations: u32,
    /// `|det J_e|` at `q`.
    pub manipulability: f64,
    /// Largest of the position (m) and orientation (rad) errors at `q`.
    pub error: f64,
    pub converged: bool,
}

/// A Cartesian reference, checked over its whole path.
#[derive(Clone, Debug)]
pub struct CartesianPath<const N: usize> {
    spec: PathSpec<N>,
    chain: Chain<N>,
    tool: Se3,
    q0: SVector<f64, N>,
    p0: Vector3<f64>,
    r0: Matrix3<f64>,
    /// Rows 6..N of `J_e`: an orthonormal basis of the null space of `J(q_0)` (unused rows
    /// for N = 6).
    null: [SVector<f64, N>; 2],
    /// Unit vectors of the path: the line's direction, or the circle's `u` (from the centre
    /// to `p_0`) and `w = n × u`.
    u: Vector3<f64>,
    w: Vector3<f64>,
    /// The circle's centre and radius (0 for a line).
    centre: Vector3<f64>,
    radius: f64,
    length: f64,
    /// Time from `t_start` to the stop, s.
    duration: f64,
    grid_dt: f64,
    /// q at `t_start + k grid_dt`, k = 0 ..= K.
    grid: Vec<SVector<f64, N>>,
}

/// The arc length s (m) and its first two derivatives at time `tau` after the start, for a
/// path of `length` at `speed` with smooth ramps of `ramp`: the speed rises as
/// `v (10u³ − 15u⁴ + 6u⁵)`, `u = τ / ramp`, cruises at `v`, and falls symmetrically to stop
/// at `length`.
pub fn time_scaling(length: f64, speed: f64, ramp: f64, tau: f64) -> (f64, f64, f64) {
    let total = length / speed + ramp;
    // s = v T S(u) with S' = σ: S(u) = 5u⁴/2 − 3u⁵ + u⁶.
    let ramp_up = |u: f64| {
        let (u2, u3) = (u * u, u * u * u);
        (
            speed * ramp * u2 * u2 * (2.5 - 3.0 * u + u2),
            speed * u3 * (10.0 - 15.0 * u + 6.0 * u2),
            speed * u2 * (30.0 - 60.0 * u + 30.0 * u2) / ramp,
        )
    };
    if tau <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if tau >= total {
        (length, 0.0, 0.0)
    } else if tau < ramp {
        ramp_up(tau / ramp)
    } else if tau <= total - ramp {
        (speed * (0.5 * ramp + (tau - ramp)), speed, 0.0)
    } else {
        let (s, ds, dds) = ramp_up((total - tau) / ramp);
        (length - s, ds, -dds)
    }
}

fn finite3(x: &[f64; 3]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// The circle's unit normal and the unit direction from the start to the centre (`toward`
/// projected on the plane), or `None` if either is degenerate.
fn circle_axes(
    normal: &Vector3<f64>,
    toward: &Vector3<f64>,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let n = normal.try_normalize(0.0)?;
    let d = toward - n * n.dot(toward);
    if d.norm() <= 1e-9 * toward.norm() {
        return None;
    }
    Some((n, d.try_normalize(0.0)?))
}

/// The orientation error of `e = R_0 Rᵀ` as a rotation vector for Newton: `sin θ` times the
/// axis, the vee of the skew part of `e` (`(e − eᵀ)/2`). It is exact to first order and
/// vanishes exactly at `e = I`, where the angle from `acos((tr e − 1)/2)` would lose half the
/// digits (an error of 1e-8 rad reads as zero); Newton, warm-started within a few degrees,
/// never sees θ near 90°.
fn orientation_error(e: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        e[(2, 1)] - e[(1, 2)],
        e[(0, 2)] - e[(2, 0)],
        e[(1, 0)] - e[(0, 1)],
    )
}

fn fmt3(x: &Vector3<f64>) -> String {
    format!("({:.6}, {:.6}, {:.6})", x.x, x.y, x.z)
}

impl<const N: usize> PathSpec<N> {
    /// Checks the numbers on their own (the path against the arm is checked by
    /// [`CartesianPath::new`]).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(format!(
                "path_speed = {} m/s is invalid: a Cartesian path needs a positive, finite speed",
                self.speed
            ));
        }
        if !(self.ramp_time.is_finite() && self.ramp_time > 0.0) {
            return Err(format!(
                "path_ramp_time = {} s is invalid: it must be positive and finite (the smooth start and stop)",
                self.ramp_time
            ));
        }
        if !self.t_start.is_finite() || self.q_start.iter().any(|x| !x.is_finite()) {
            return Err("t_start and q_start must be finite".into());
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!(
                "ik_tolerance = {} is invalid: it must be positive and finite",
                self.tolerance
            ));
        }
        if self.max_iterations == 0 {
            return Err("ik_max_iterations must be at least 1".into());
        }
        if !(self.min_manipulability.is_finite() && self.min_manipulability >= 0.0) {
            return Err(format!(
                "min_manipulability = {} is invalid: it must be >= 0 and finite",
                self.min_manipulability
            ));
        }
        match self.shape {
            PathShape::Line { offset } => {
                let o = Vector3::from(offset);
                if !finite3(&offset) || o.norm() == 0.0 {
                    return Err(format!(
                        "line_offset = {} m is invalid: the line needs a finite, non-zero offset",
                        fmt3(&o)
                    ));
                }
            }
            PathShape::Circle {
                radius,
                normal,
                toward,
                turns,
            } => {
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(format!(
                        "circle_radius = {radius} m is invalid: it must be positive and finite"
                    ));
                }
                let n = Vector3::from(normal);
                if !finite3(&normal) || n.norm() == 0.0 {
                    return Err(format!(
                        "circle_normal = {} is invalid: it must be finite and non-zero",
                        fmt3(&n)
                    ));
                }
                if !finite3(&toward) || circle_axes(&n, &Vector3::from(toward)).is_none() {
                    return Err(format!(
                        "circle_center_direction = {} is invalid: it must be finite and not parallel to circle_normal = {} (its part in the circle's plane points to the centre)",
                        fmt3(&Vector3::from(toward)),
                        fmt3(&n)
                    ));
                }
                if !(turns.is_finite() && turns > 0.0) {
                    return Err(format!(
                        "circle_turns = {turns} is invalid: it must be positive and finite"
                    ));
                }
            }
        }
        Ok(())
    }
}

impl<const N: usize> CartesianPath<N> {
    /// Rows of `J_e` beyond the pose's 6: the self-motion's dimension.
    const EXTRA: usize = N.saturating_sub(6);

    /// The path from `spec` for the arm `chain` with tool frame `tool` and joint limits
    /// `lower`, `upper`, checked at every node of its grid; refused with the reason, the
    /// time and the pose where it fails.
    pub fn new(
        spec: PathSpec<N>,
        chain: &Chain<N>,
        tool: &Se3,
        lower: &[f64; N],
        upper: &[f64; N],
    ) -> Result<Self, String> {
        if N < 6 {
            return Err(format!(
                "a Cartesian path holds the tool's full pose (6 coordinates): it needs at least 6 joints, this arm has {N}"
            ));
        }
        if N > 8 {
            return Err(format!("at most 8 joints (got {N})"));
        }
        spec.validate()?;
        let q0 = SVector::<f64, N>::from(spec.q_start);
        let mut ws = Workspace::<N>::default();
        let (pose, j) = chain.tool_jacobian(&mut ws, &q0, tool);
        // The self-motion at q0: the range of the projector I − Jᵀ (J Jᵀ)⁻¹ J, rank N − 6,
        // orthonormalised column by column (the largest remaining column first).
        let mut null = [SVector::<f64, N>::zeros(); 2];
        if N > 6 {
            let jjt = (j * j.transpose()).try_inverse().ok_or_else(|| {
                "the start posture q_start is singular (J Jᵀ is not invertible)".to_string()
            })?;
            let proj = SMatrix::<f64, N, N>::identity() - j.transpose() * jjt * j;
            for k in 0..Self::EXTRA {
                let mut best = SVector::<f64, N>::zeros();
                for c in 0..N {
                    let mut x = proj.column(c).into_owned();
                    for b in &null[..k] {
                        x -= b * b.dot(&x);
                    }
                    if x.norm() > best.norm() {
                        best = x;
                    }
                }
                null[k] = best / best.norm();
            }
        }
        let p0 = pose.trans;
        let (u, w, centre, radius, length) = match spec.shape {
            PathShape::Line { offset } => {
                let o = Vector3::from(offset);
                (o / o.norm(), Vector3::zeros(), p0, 0.0, o.norm())
            }
            PathShape::Circle {
                radius,
                normal,
                toward,
                turns,
            } => {
                let (n, d) = circle_axes(&Vector3::from(normal), &Vector3::from(toward))
                    .ok_or("the circle's axes are degenerate")?;
                // u: from the centre to p0.
                let u = -d;
                (
                    u,
                    n.cross(&u),
                    p0 + d * radius,
                    radius,
                    turns * 2.0 * std::f64::consts::PI * radius,
                )
            }
        };
        if length < spec.speed * spec.ramp_time {
            return Err(format!(
                "the path is {length} m long, shorter than its smooth start and stop need at path_speed = {} m/s and path_ramp_time = {} s (path_speed x path_ramp_time = {} m): lower either, or lengthen the path",
                spec.speed,
                spec.ramp_time,
                spec.speed * spec.ramp_time
            ));
        }
        let duration = length / spec.speed + spec.ramp_time;
        let dt_max = GRID_MAX_DT.min(GRID_MAX_DS / spec.speed);
        let nodes = (duration / dt_max).ceil();
        if nodes.is_nan() || nodes >= GRID_MAX_NODES as f64 {
            return Err(format!(
                "the path takes {duration} s: more than {GRID_MAX_NODES} nodes of its check ({dt_max} s apart)"
            ));
        }
        let k_max = (nodes as usize).max(1);
        let mut path = Self {
            spec,
            chain: chain.clone(),
            tool: *tool,
            q0,
            p0,
            r0: pose.rot,
            null,
            u,
            w,
            centre,
            radius,
            length,
            duration,
            grid_dt: duration / k_max as f64,
            grid: Vec::with_capacity(k_max + 1),
        };
        path.grid.push(q0);
        let mut q = q0;
        for k in 0..=k_max {
            let t = spec.t_start + k as f64 * path.grid_dt;
            let sol = path.solve(&mut ws, t, q);
            let at = |why: String| {
                format!(
                    "the Cartesian path is refused at t = {t} s, tool position {} m (base frame): {why}",
                    fmt3(&path.point(t).p)
                )
            };
            // First: a singular J_e (at the start posture, say) stops Newton too, and is not
            // a pose out of reach.
            if sol.manipulability < spec.min_manipulability || sol.manipulability == 0.0 {
                return Err(at(format!(
                    "|det J_e| = {:e} (min_manipulability = {:e}): the path meets a singularity",
                    sol.manipulability, spec.min_manipulability
                )));
            }
            if !sol.converged {
                return Err(at(format!(
                    "the inverse kinematics did not reach the pose within ik_tolerance = {:e} after {} iterations (error {:e}): the path leaves the workspace",
                    spec.tolerance, sol.iterations, sol.error
                )));
            }
            for i in 0..N {
                if !(sol.q[i] >= lower[i] && sol.q[i] <= upper[i]) {
                    return Err(at(format!(
                        "joint {} at {} leaves its limits [{}, {}]",
                        i + 1,
                        sol.q[i],
                        lower[i],
                        upper[i]
                    )));
                }
            }
            q = sol.q;
            if k > 0 {
                path.grid.push(q);
            }
        }
        Ok(path)
    }

    pub fn spec(&self) -> &PathSpec<N> {
        &self.spec
    }

    /// Time from the start of the motion to its stop, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The path's length, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The tool's start pose (the pose at `q_start`), held along the path.
    pub fn start_pose(&self) -> Se3 {
        Se3::new(self.r0, self.p0)
    }

    /// The nodes of the check at construction.
    pub fn grid(&self) -> (f64, &[SVector<f64, N>]) {
        (self.grid_dt, &self.grid)
    }

    /// The desired tool position and its derivatives at time `t`.
    pub fn point(&self, t: f64) -> PathPoint {
        let (s, ds, dds) = time_scaling(
            self.length,
            self.spec.speed,
            self.spec.ramp_time,
            t - self.spec.t_start,
        );
        match self.spec.shape {
            PathShape::Line { .. } => PathPoint {
                p: self.p0 + self.u * s,
                dp: self.u * ds,
                ddp: self.u * dds,
            },
            PathShape::Circle { .. } => {
                let (sin, cos) = (s / self.radius).sin_cos();
                let radial = self.u * cos + self.w * sin;
                let tangent = self.w * cos - self.u * sin;
                PathPoint {
                    p: self.centre + radial * self.radius,
                    dp: tangent * ds,
                    ddp: tangent * dds - radial * (ds * ds / self.radius),
                }
            }
        }
    }

    /// The extended Jacobian `[J; Cᵀ]` from the 6×N Jacobian.
    fn extended(&self, j: &SMatrix<f64, 6, N>) -> SMatrix<f64, N, N> {
        let mut e = SMatrix::<f64, N, N>::zeros();
        e.fixed_view_mut::<6, N>(0, 0).copy_from(j);
        for k in 0..Self::EXTRA {
            e.row_mut(6 + k).copy_from(&self.null[k].transpose());
        }
        e
    }

    /// The right-hand side `[a; b; 0]` of size N.
    fn rhs(a: &Vector3<f64>, b: &Vector3<f64>, tail: impl Fn(usize) -> f64) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| match i {
            0..3 => a[i],
            3..6 => b[i - 3],
            _ => tail(i - 6),
        })
    }

    /// Newton from `q` for the pose at time `t`, then `q̇`, `q̈` there.
    pub fn solve(&self, ws: &mut Workspace<N>, t: f64, mut q: SVector<f64, N>) -> Solution<N> {
        let target = self.point(t);
        let mut iterations = 0;
        // Once within the tolerance, one more Newton step takes q to rounding level
        // (quadratic convergence), so that q(t) is smooth in t well below the tolerance.
        let mut polished = false;
        loop {
            let (pose, j) = self.chain.tool_jacobian(ws, &q, &self.tool);
            let ep = target.p - pose.trans;
            let er = orientation_error(&(self.r0 * pose.rot.transpose()));
            let dq0 = q - self.q0;
            let en = |k: usize| -self.null[k].dot(&dq0);
            let error = ep.abs().max().max(er.abs().max());
            let lu = Lu::new(self.extended(&j));
            let manipulability = lu.det.abs();
            let converged = error <= self.spec.tolerance
                && (0..Self::EXTRA).all(|k| en(k).abs() <= self.spec.tolerance);
            if (converged && polished) || iterations >= self.spec.max_iterations {
                let dq = lu
                    .solve(&Self::rhs(&target.dp, &Vector3::zeros(), |_| 0.0))
                    .unwrap_or_else(SVector::zeros);
                let bias = Chain::tool_bias_acceleration(ws, &dq, &pose.trans);
                let lin = target.ddp - bias.fixed_rows::<3>(0);
                let ang = -bias.fixed_rows::<3>(3).into_owned();
                let ddq = lu
                    .solve(&Self::rhs(&lin, &ang, |_| 0.0))
                    .unwrap_or_else(SVector::zeros);
                let finite = dq.iter().chain(ddq.iter()).all(|x| x.is_finite());
                return Solution {
                    q,
                    dq,
                    ddq,
                    iterations,
                    manipulability,
                    error,
                    converged: converged && finite,
                };
            }
            let Some(step) = lu.solve(&Self::rhs(&ep, &er, en)) else {
                return Solution {
                    q,
                    dq: SVector::zeros(),
                    ddq: SVector::zeros(),
                    iterations,
                    manipulability,
                    error,
                    converged: false,
                };
            };
            q += step;
            iterations += 1;
            polished = converged;
        }
    }

    /// The reference at time `t`: Newton from the grid's nearest node. Allocates nothing.
    pub fn eval(&self, t: f64) -> Solution<N> {
        let k = ((t - self.spec.t_start) / self.grid_dt)
            .round()
            .clamp(0.0, (self.grid.len() - 1) as f64) as usize;
        self.solve(&mut Workspace::default(), t, self.grid[k])
    }
}

/// LU factors with partial pivoting of a square matrix, on the stack (nalgebra's needs
/// dimension bounds a generic N cannot state).
struct Lu<const N: usize> {
    a: SMatrix<f64, N, N>,
    perm: [usize; N],
    det: f64,
}

impl<const N: usize> Lu<N> {
    fn new(mut a: SMatrix<f64, N, N>) -> Self {
        let mut perm: [usize; N] = core::array::from_fn(|i| i);
        let mut det = 1.0;
        for k in 0..N {
            let p = (k..N)
                .max_by(|&x, &y| a[(x, k)].abs().total_cmp(&a[(y, k)].abs()))
                .unwrap_or(k);
            if p != k {
                a.swap_rows(p, k);
                perm.swap(p, k);
                det = -det;
            }
            let pivot = a[(k, k)];
            det *= pivot;
            if pivot == 0.0 {
                continue;
            }
            for i in k + 1..N {
                let f = a[(i, k)] / pivot;
                a[(i, k)] = f;
                for c in k + 1..N {
                    a[(i, c)] -= f * a[(k, c)];
                }
            }
        }
        Self { a, perm, det }
    }

    /// `A⁻¹ b`, or `None` if A is singular.
    fn solve(&self, b: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        if self.det == 0.0 || !self.det.is_finite() {
            return None;
        }
        let mut x = SVector::<f64, N>::from_fn(|i, _| b[self.perm[i]]);
        for i in 0..N {
            for c in 0..i {
                x[i] -= self.a[(i, c)] * x[c];
            }
        }
        for i in (0..N).rev() {
            for c in i + 1..N {
                x[i] -= self.a[(i, c)] * x[c];
            }
            x[i] /= self.a[(i, i)];
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_scaling_is_smooth_and_reaches_the_length() {
        let (l, v, r) = (0.3, 0.2, 0.4);
        let total = l / v + r;
        let h = 1e-6;
        for k in 1..400 {
            let tau = total * k as f64 / 400.0;
            let (a, b, c) = (
                time_scaling(l, v, r, tau - h),
                time_scaling(l, v, r, tau),
                time_scaling(l, v, r, tau + h),
            );
            assert!(((c.0 - a.0) / (2.0 * h) - b.1).abs() < 1e-8, "ds at {tau}");
            assert!(((c.1 - a.1) / (2.0 * h) - b.2).abs() < 1e-6, "dds at {tau}");
            assert!(b.1 <= v + 1e-15 && b.2.abs() <= 1.875 * v / r + 1e-12);
        }
        assert_eq!(time_scaling(l, v, r, total), (l, 0.0, 0.0));
        assert_eq!(time_scaling(l, v, r, -1.0), (0.0, 0.0, 0.0));
        let mid = time_scaling(l, v, r, r);
        assert!((mid.0 - 0.5 * v * r).abs() < 1e-15 && mid.1 == v);
    }

    use crate::robots::Builtin;
    use std::f64::consts::PI;

    /// Postures away from singularities, inside the limits.
    pub(crate) fn posture(b: Builtin) -> Vec<f64> {
        match b {
            Builtin::Panda => vec![
                0.0,
                -PI / 4.0,
                0.0,
                -3.0 * PI / 4.0,
                0.0,
                PI / 2.0,
                PI / 4.0,
            ],
            Builtin::Ur5 => vec![0.0, -PI / 2.0, PI / 2.0, -PI / 2.0, -PI / 2.0, 0.0],
            Builtin::Puma560 => vec![0.0, -PI / 4.0, PI, 0.0, PI / 4.0, 0.0],
            Builtin::TwoLink => vec![0.0, 0.0],
        }
    }

    fn spec<const N: usize>(b: Builtin, shape: PathShape) -> PathSpec<N> {
        let q = posture(b);
        PathSpec {
            shape,
            q_start: core::array::from_fn(|i| q[i]),
            speed: 0.2,
            ramp_time: 0.25,
            t_start: 0.1,
            tolerance: 1e-12,
            max_iterations: 20,
            min_manipulability: 1e-4,
        }
    }

    pub(crate) fn build<const N: usize>(
        b: Builtin,
        shape: PathShape,
    ) -> Result<CartesianPath<N>, String> {
        let d = b.description().unwrap();
        let chain = d.chain::<N>().unwrap();
        let lower = core::array::from_fn(|i| d.joints[i].lower);
        let upper = core::array::from_fn(|i| d.joints[i].upper);
        CartesianPath::new(spec(b, shape), &chain, &d.tool.placement, &lower, &upper)
    }

    const LINE: PathShape = PathShape::Line {
        offset: [0.05, -0.1, 0.08],
    };
    const CIRCLE: PathShape = PathShape::Circle {
        radius: 0.06,
        normal: [0.0, 0.0, 1.0],
        toward: [0.0, -1.0, 0.0],
        turns: 1.0,
    };

    /// Along the path: FK(q) on the path, orientation held, q̇ and q̈ the central
    /// differences of q and q̇; returns the worst of each and the iterations per solve.
    fn follow<const N: usize>(path: &CartesianPath<N>) -> [f64; 5] {
        let mut ws = Workspace::<N>::default();
        let chain = &path.chain;
        let (mut pos, mut rot, mut vel, mut acc, mut iters) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0u32);
        let n = 997;
        let h = 1e-5;
        let t0 = path.spec.t_start - 0.05;
        for k in 0..=n {
            let t = t0 + (path.duration + 0.1) * k as f64 / n as f64;
            let s = path.eval(t);
            assert!(s.converged, "t = {t}");
            iters = iters.max(s.iterations);
            let pose = chain.tool_pose(&mut ws, &s.q, &path.tool);
            pos = pos.max((pose.trans - path.point(t).p).norm());
            rot = rot.max((pose.rot - path.r0).abs().max());
            let (a, c) = (path.eval(t - h), path.eval(t + h));
            vel = vel.max(((c.q - a.q) / (2.0 * h) - s.dq).abs().max());
            acc = acc.max(((c.dq - a.dq) / (2.0 * h) - s.ddq).abs().max());
        }
        [pos, rot, vel, acc, iters as f64]
    }

    #[test]
    fn the_reference_follows_lines_and_circles_with_consistent_derivatives() {
        for shape in [LINE, CIRCLE] {
            let r6 = [
                follow(&build::<6>(Builtin::Ur5, shape).unwrap()),
                follow(&build::<6>(Builtin::Puma560, shape).unwrap()),
            ];
            let r7 = follow(&build::<7>(Builtin::Panda, shape).unwrap());
            for (name, r) in [("UR5", r6[0]), ("PUMA 560", r6[1]), ("Panda", r7)] {
                println!(
                    "{shape:?} {name}: |dp| {:e} m, |dR| {:e}, dq {:e}, ddq {:e}, iterations {}",
                    r[0], r[1], r[2], r[3], r[4]
                );
                assert!(r[0] < 1e-9 && r[1] < 1e-9, "{name}: {r:?}");
                assert!(r[2] < 1e-7 && r[3] < 1e-5, "{name}: {r:?}");
            }
        }
    }

    /// At the start posture the Panda's `q̇ = J_e⁻¹ [ẋ; 0]` is the pseudo-inverse's `J⁺ ẋ` (the
    /// minimum-norm joint velocity), and along the path `J q̇` is the tool's velocity with no
    /// rotation.
    #[test]
    fn at_the_start_the_seven_joint_velocity_is_the_pseudo_inverse_and_along_the_path_j_qdot_is_xdot()
     {
        let path = build::<7>(Builtin::Panda, CIRCLE).unwrap();
        let mut ws = Workspace::<7>::default();
        let (_, j) = path.chain.tool_jacobian(&mut ws, &path.q0, &path.tool);
        let lu = Lu::new(path.extended(&j));
        let pinv = nalgebra::DMatrix::from_column_slice(6, 7, j.as_slice())
            .pseudo_inverse(1e-12)
            .unwrap();
        let mut rng = crate::rng::Xoshiro256::from_seed(11);
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            let x = SVector::<f64, 6>::from_fn(|_, _| rng.uniform_symmetric(1.0));
            let (a, b) = (
                x.fixed_rows::<3>(0).into_owned(),
                x.fixed_rows::<3>(3).into_owned(),
            );
            let dq = lu.solve(&CartesianPath::<7>::rhs(&a, &b, |_| 0.0)).unwrap();
            let dp = &pinv * nalgebra::DVector::from_column_slice(x.as_slice());
            worst = worst.max((0..7).map(|i| (dq[i] - dp[i]).abs()).fold(0.0, f64::max));
        }
        println!("J_e^-1 [x; 0] - J+ x at q_start: {worst:e}");
        assert!(worst < 1e-12, "{worst:e}");
        let mut along: f64 = 0.0;
        for k in 0..=200 {
            let t = path.spec.t_start + path.duration * k as f64 / 200.0;
            let s = path.eval(t);
            let (_, j) = path.chain.tool_jacobian(&mut ws, &s.q, &path.tool);
            let v = j * s.dq;
            let want = path.point(t).dp;
            along = along.max((v.fixed_rows::<3>(0) - want).abs().max());
            along = along.max(v.fixed_rows::<3>(3).abs().max());
        }
        println!("|J q' - x'| along the path: {along:e}");
        assert!(along < 1e-12, "{along:e}");
    }

    fn build_with<const N: usize>(
        b: Builtin,
        edit: impl FnOnce(&mut PathSpec<N>, &mut [f64; N], &mut [f64; N]),
    ) -> Result<CartesianPath<N>, String> {
        let d = b.description().unwrap();
        let chain = d.chain::<N>().unwrap();
        let mut lower = core::array::from_fn(|i| d.joints[i].lower);
        let mut upper = core::array::from_fn(|i| d.joints[i].upper);
        let mut s = spec(b, LINE);
        edit(&mut s, &mut lower, &mut upper);
        CartesianPath::new(s, &chain, &d.tool.placement, &lower, &upper)
    }

    #[test]
    fn a_path_out_of_reach_through_a_singularity_or_beyond_a_limit_is_refused_with_the_time_and_pose()
     {
        // Three metres along x: the UR5 first passes its wrist over the base axis (the
        // shoulder singularity) ...
        let line = PathShape::Line {
            offset: [3.0, 0.0, 0.0],
        };
        let e = build_with::<6>(Builtin::Ur5, |s, _, _| s.shape = line).unwrap_err();
        println!("{e}");
        assert!(e.contains("the path meets a singularity"), "{e}");
        assert!(
            e.contains("refused at t = ") && e.contains("tool position ("),
            "{e}"
        );
        // ... and without the singularity check, the pose is out of reach.
        let e = build_with::<6>(Builtin::Ur5, |s, _, _| {
            s.shape = line;
            s.min_manipulability = 0.0;
        })
        .unwrap_err();
        println!("{e}");
        assert!(e.contains("leaves the workspace"), "{e}");
        assert!(
            e.contains("refused at t = ") && e.contains("tool position ("),
            "{e}"
        );
        // A manipulability the start posture already lacks: refused at the start.
        let e = build_with::<7>(Builtin::Panda, |s, _, _| s.min_manipulability = 1e3).unwrap_err();
        println!("{e}");
        assert!(e.contains("singularity"), "{e}");
        assert!(e.contains("refused at t = 0.1 s"), "{e}");
        // The PUMA 560 stretched out at q = 0 (elbow and wrist singular): refused at the start,
        // as a singularity (Newton stops there too, but the pose is within reach).
        let e = build_with::<6>(Builtin::Puma560, |s, _, _| s.q_start = [0.0; 6]).unwrap_err();
        println!("{e}");
        assert!(
            e.contains("refused at t = 0.1 s") && e.contains("singularity"),
            "{e}"
        );
        // A PUMA 560 circle that runs into a singularity.
        let e = build_with::<6>(Builtin::Puma560, |s, _, _| {
            s.shape = PathShape::Circle {
                radius: 0.06,
                normal: [0.0, 1.0, 0.0],
                toward: [1.0, 0.0, 0.0],
                turns: 1.0,
            }
        })
        .unwrap_err();
        println!("{e}");
        assert!(
            e.contains("singularity") && e.contains("|det J_e| = "),
            "{e}"
        );
        // Joint 2 held within 10 mrad of its start: the line needs more.
        let e = build_with::<6>(Builtin::Puma560, |s, lo, up| {
            lo[1] = s.q_start[1] - 0.01;
            up[1] = s.q_start[1] + 0.01;
        })
        .unwrap_err();
        println!("{e}");
        assert!(
            e.contains("joint 2 at ") && e.contains("leaves its limits"),
            "{e}"
        );
        // Fewer than 6 joints cannot hold a pose.
        let d = Builtin::TwoLink.description().unwrap();
        let chain = d.chain::<2>().unwrap();
        let two = PathSpec::<2> {
            q_start: [0.1, 0.2],
            ..spec::<2>(Builtin::TwoLink, LINE)
        };
        let e =
            CartesianPath::new(two, &chain, &d.tool.placement, &[-9.0; 2], &[9.0; 2]).unwrap_err();
        assert!(e.contains("at least 6 joints"), "{e}");
    }

    #[test]
    fn bad_numbers_are_refused_naming_the_parameter() {
        let circle =
            |radius: f64, normal: [f64; 3], toward: [f64; 3], turns: f64| PathShape::Circle {
                radius,
                normal,
                toward,
                turns,
            };
        let z = [0.0, 0.0, 1.0];
        let y = [0.0, -1.0, 0.0];
        type Edit = Box<dyn Fn(&mut PathSpec<6>)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|s| s.speed = 0.0), "path_speed = 0"),
            (Box::new(|s| s.speed = -0.1), "path_speed = -0.1"),
            (Box::new(|s| s.speed = f64::NAN), "path_speed = NaN"),
            (Box::new(|s| s.ramp_time = 0.0), "path_ramp_time = 0"),
            (Box::new(|s| s.tolerance = 0.0), "ik_tolerance = 0"),
            (
                Box::new(|s| s.min_manipulability = -1.0),
                "min_manipulability = -1",
            ),
            (
                Box::new(|s| s.shape = PathShape::Line { offset: [0.0; 3] }),
                "line_offset",
            ),
            (
                Box::new(move |s| s.shape = circle(0.0, z, y, 1.0)),
                "circle_radius = 0",
            ),
            (
                Box::new(move |s| s.shape = circle(-0.05, z, y, 1.0)),
                "circle_radius = -0.05",
            ),
            (
                Box::new(move |s| s.shape = circle(0.05, [0.0; 3], y, 1.0)),
                "circle_normal",
            ),
            (
                Box::new(move |s| s.shape = circle(0.05, z, [0.0, 0.0, -2.0], 1.0)),
                "circle_center_direction",
            ),
            (
                Box::new(move |s| s.shape = circle(0.05, z, y, 0.0)),
                "circle_turns = 0",
            ),
            // 2 cm at 0.2 m/s with 0.25 s ramps: the ramps alone cover 5 cm.
            (
                Box::new(|s| {
                    s.shape = PathShape::Line {
                        offset: [0.02, 0.0, 0.0],
                    }
                }),
                "shorter than its smooth start and stop",
            ),
        ];
        for (edit, want) in cases {
            let e = build_with::<6>(Builtin::Ur5, |s, _, _| edit(s)).unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        }
    }
}
