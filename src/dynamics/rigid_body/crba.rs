//! The composite-rigid-body algorithm on a forward pass of its own: `M(q)` alone, in fewer
//! instructions than the world-frame passes the other algorithms share.
//!
//! [`Chain::crba`] computes the same `M_ij = S_i · (I^c_j S_j)` (`i ≤ j`, base frame) as
//! [`Chain::crba_world`], the CRBA of [`Chain::terms_with`] and `mass_and_bias`, equal to it
//! to rounding, but
//!
//! - keeps rotations and inertias as columns of four lanes (the fourth zero), so that the
//!   compiler turns each column operation into one vector instruction;
//! - folds the translation terms of the inertia transform into the new first moment and one
//!   scalar: `I' = R I Rᵀ − t uᵀ − y tᵀ + (t·(u + y)) E` with `y = R h`, `u = y + m t`, and
//!   carries the `(·) E` part as a scalar of its own through the composite sums (the
//!   rotational inertia is `cols + d E`);
//! - sums the composites in the backward loop that forms column `j` of `M`, as
//!   `S_i · F_j` for every `i` at once (the axes stored by component), and keeps the upper
//!   triangle, mirrored.
//!
//! Instruction counts beside Pinocchio's (`benches/pinocchio/crba_instructions.sh`) are in
//! docs/performance.md §6.

use nalgebra::{SMatrix, SVector, Vector3};

use super::chain::{Chain, JointKind, Workspace};
use super::spatial::rotation_matrix;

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

/// A body inertia (or a composite) in the base frame, about its origin: mass `m`, first
/// moment `h`, and the rotational inertia `cols + d E` (columns `c`).
#[derive(Clone, Copy)]
struct Body {
    m: f64,
    d: f64,
    h: V,
    c: [V; 3],
}

impl Body {
    const ZERO: Self = Self {
        m: 0.0,
        d: 0.0,
        h: [0.0; 4],
        c: [[0.0; 4]; 3],
    };

    #[inline(always)]
    fn add(&mut self, o: &Body) {
        self.m += o.m;
        self.d += o.d;
        self.h = add(self.h, o.h);
        for k in 0..3 {
            self.c[k] = add(self.c[k], o.c[k]);
        }
    }

    /// The momentum `(n, f)` of the body moving with `(w, v)`: `n = I w + h × v`,
    /// `f = m v − h × w`.
    #[inline(always)]
    fn apply(&self, w: V, v: V) -> (V, V) {
        let iw = add(
            combine(self.c[0], self.c[1], self.c[2], w[0], w[1], w[2]),
            scale(w, self.d),
        );
        (
            add(iw, cross(self.h, v)),
            sub(scale(v, self.m), cross(self.h, w)),
        )
    }
}

impl<const N: usize> Chain<N> {
    /// The mass matrix `M(q)` (composite-rigid-body algorithm), armature included: equal to
    /// [`Chain::crba_world`] to rounding, in fewer instructions (see the module's notes).
    /// `_ws` is not used (the pass keeps its scratch on the stack); it keeps the signature
    /// of the other algorithms.
    pub fn crba(&self, _ws: &mut Workspace<N>, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        // Joint axes S_i = (w, v) in the base frame by component ([k][i], k = wx..vz), and
        // the bodies' inertias there.
        let mut s = [[0.0; N]; 6];
        let mut body = [Body::ZERO; N];
        // The pose of the previous body: rotation (columns) and origin.
        let mut r: [V; 3] = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
        let mut t: V = [0.0; 4];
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
                    let (sn, c) = q[i].sin_cos();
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
            for k in 0..3 {
                s[k][i] = w[k];
                s[k + 3][i] = v[k];
            }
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
            body[i] = Body {
                m,
                d: dot(tt, add(u, y)),
                h: u,
                c: [icol(0), icol(1), icol(2)],
            };
            (r, t) = (rr, tt);
        }
        // Backward: the composite of bodies j..N, then S_i · F_j for every i (kept for i ≤ j).
        let mut m = SMatrix::<f64, N, N>::zeros();
        let mut c = Body::ZERO;
        for j in (0..N).rev() {
            c.add(&body[j]);
            let (n, f) = c.apply(
                [s[0][j], s[1][j], s[2][j], 0.0],
                [s[3][j], s[4][j], s[5][j], 0.0],
            );
            let mut col = [0.0; N];
            for (i, x) in col.iter_mut().enumerate() {
                *x = (s[0][i] * n[0] + s[1][i] * n[1] + s[2][i] * n[2])
                    + (s[3][i] * f[0] + s[4][i] * f[1] + s[5][i] * f[2]);
            }
            for i in 0..j {
                m[(i, j)] = col[i];
                m[(j, i)] = col[i];
            }
            m[(j, j)] = col[j] + self.links[j].armature;
        }
        m
    }
}
