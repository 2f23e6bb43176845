//! The composite-rigid-body algorithm on a forward pass of its own: `M(q)` alone, faster than
//! the world-frame passes the other algorithms share.
//!
//! [`Chain::crba`] computes the same `M_ij = S_i · (I^c_j S_j)` (`i ≤ j`, base frame) as
//! [`Chain::crba_world`], the CRBA of [`Chain::terms_with`] and `mass_and_bias`, equal to it
//! to rounding, but
//!
//! - keeps the poses and the rotation of each body inertia as columns of four lanes (the
//!   fourth zero), so that the compiler turns each column operation into vector
//!   instructions, and takes the joints' sines and cosines before the chain of poses;
//! - folds the translation terms of the inertia transform into the new first moment:
//!   `I' = R I Rᵀ − t uᵀ − y tᵀ + (t·(u + y)) E` with `y = R h` and `u = y + m t` (the new
//!   first moment): two outer products and a dot product, where [`Inertia::transformed`]
//!   forms `m t tᵀ` and two dot products besides;
//! - sums the composites in the backward loop that forms column `j` of `M`, so that none is
//!   stored, and computes the upper triangle only, mirrored as it goes.
//!
//! Timings and instruction counts beside Pinocchio's are in docs/performance.md §6.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::chain::{Chain, JointKind, Workspace};
use super::spatial::{Inertia, Motion, rotation_matrix};

/// A 3-vector in four lanes, the fourth zero.
type V = [f64; 4];

#[inline(always)]
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

#[inline(always)]
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

#[inline(always)]
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s]
}

/// `a x + b y + c z`, a 3×3 matrix of columns `a, b, c` applied to `(x, y, z)`.
#[inline(always)]
fn combine(a: V, b: V, c: V, x: f64, y: f64, z: f64) -> V {
    add(add(scale(a, x), scale(b, y)), scale(c, z))
}

#[inline(always)]
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
        0.0,
    ]
}

#[inline(always)]
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl<const N: usize> Chain<N> {
    /// The mass matrix `M(q)` (composite-rigid-body algorithm), armature included: equal to
    /// [`Chain::crba_world`] to rounding, on a forward pass of its own (see the module's
    /// notes). It leaves the axes `ws.s` and the base-frame inertias `ws.inertia` as
    /// [`Chain::kinematics`] does (to rounding); the poses and composites are not set.
    pub fn crba(&self, ws: &mut Workspace<N>, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        // The pose of the previous body: rotation (columns) and origin.
        let mut r: [V; 3] = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
        let mut t: V = [0.0; 4];
        // The joints' sines and cosines first, so that no call interrupts the chain of
        // poses (its vector registers would be saved around each call).
        let mut sc = [(0.0, 1.0); N];
        for (i, l) in self.links.iter().enumerate() {
            if l.kind == JointKind::Revolute && l.axis == Vector3::z() {
                sc[i] = q[i].sin_cos();
            }
        }
        for (i, l) in self.links.iter().enumerate() {
            // The joint frame at q = 0: (r, t) ∘ placement.
            let (pr, pt) = (&l.placement.rot, &l.placement.trans);
            let col = |b: usize| combine(r[0], r[1], r[2], pr[(0, b)], pr[(1, b)], pr[(2, b)]);
            let mut rr: [V; 3] = [col(0), col(1), col(2)];
            let mut tt = add(combine(r[0], r[1], r[2], pt[0], pt[1], pt[2]), t);
            let z_axis = l.axis == Vector3::z();
            match l.kind {
                // A rotation about the frame's z axis (every DH joint) mixes two columns.
                JointKind::Revolute if z_axis => {
                    let (sn, c) = sc[i];
                    let (c0, c1) = (rr[0], rr[1]);
                    rr[0] = add(scale(c0, c), scale(c1, sn));
                    rr[1] = sub(scale(c1, c), scale(c0, sn));
                }
                JointKind::Revolute => {
                    let rq = rotation_matrix(&l.axis, q[i]);
                    let old = rr;
                    let col = |b: usize| {
                        combine(old[0], old[1], old[2], rq[(0, b)], rq[(1, b)], rq[(2, b)])
                    };
                    rr = [col(0), col(1), col(2)];
                }
                JointKind::Prismatic => {
                    let d = l.axis * q[i];
                    tt = add(tt, combine(rr[0], rr[1], rr[2], d[0], d[1], d[2]));
                }
            }
            let ax = if z_axis {
                rr[2]
            } else {
                let x = &l.axis;
                combine(rr[0], rr[1], rr[2], x[0], x[1], x[2])
            };
            let (w, v) = match l.kind {
                JointKind::Revolute => (ax, cross(tt, ax)),
                JointKind::Prismatic => ([0.0; 4], ax),
            };
            ws.s[i] = Motion::new(
                Vector3::new(w[0], w[1], w[2]),
                Vector3::new(v[0], v[1], v[2]),
            );
            // The body's inertia in the base frame: y = R h, T = R I, the columns of T Rᵀ
            // (column b is T times row b of R), then the translation terms.
            let (m, h, ib) = (l.inertia.mass, &l.inertia.h, &l.inertia.i);
            let y = combine(rr[0], rr[1], rr[2], h[0], h[1], h[2]);
            // T = R I, whose column k is R times column k of I.
            let tcol = |k: usize| combine(rr[0], rr[1], rr[2], ib[(0, k)], ib[(1, k)], ib[(2, k)]);
            let tr: [V; 3] = [tcol(0), tcol(1), tcol(2)];
            let u = add(y, scale(tt, m));
            // Column b of T Rᵀ − t uᵀ − y tᵀ.
            let icol = |b: usize| {
                sub(
                    combine(tr[0], tr[1], tr[2], rr[0][b], rr[1][b], rr[2][b]),
                    add(scale(tt, u[b]), scale(y, tt[b])),
                )
            };
            let (c0, c1, c2, d) = (icol(0), icol(1), icol(2), dot(tt, add(u, y)));
            ws.inertia[i] = Inertia {
                mass: m,
                h: Vector3::new(u[0], u[1], u[2]),
                i: Matrix3::new(
                    c0[0] + d,
                    c1[0],
                    c2[0],
                    c0[1],
                    c1[1] + d,
                    c2[1],
                    c0[2],
                    c1[2],
                    c2[2] + d,
                ),
            };
            (r, t) = (rr, tt);
        }
        // Backward: the composite of bodies j..N, F_j = I^c_j S_j, M_ij = S_i · F_j (i ≤ j).
        let mut m = SMatrix::<f64, N, N>::zeros();
        let mut c = Inertia::ZERO;
        for j in (0..N).rev() {
            c += ws.inertia[j];
            let f = c.apply(&ws.s[j]);
            for (i, si) in ws.s.iter().enumerate().take(j) {
                let x = si.dot(&f);
                m[(i, j)] = x;
                m[(j, i)] = x;
            }
            m[(j, j)] = ws.s[j].dot(&f) + self.links[j].armature;
        }
        m
    }
}
