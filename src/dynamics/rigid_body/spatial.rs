//! Spatial (6-D) algebra as small value types, after Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), ch. 2: motion vectors `(ω, v)`, force vectors `(n, f)`, rigid-body
//! inertias and rigid transforms.
//!
//! All quantities are expressed in some frame and taken about its origin: `v` is the velocity
//! of the body-fixed point that coincides with the origin, `n` the moment about the origin.

use core::ops::{Add, AddAssign, Mul, Neg, Sub};

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `[a]×`, the matrix of `x ↦ a × x`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// A spatial motion vector (twist, spatial acceleration, joint axis): angular part `w`
/// (rad/s), linear part `v` (m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub w: Vector3<f64>,
    pub v: Vector3<f64>,
}

/// A spatial force vector (wrench, momentum): moment `n` (N·m), force `f` (N).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub n: Vector3<f64>,
    pub f: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Self = Self {
        w: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
    };

    pub const fn new(w: Vector3<f64>, v: Vector3<f64>) -> Self {
        Self { w, v }
    }

    /// `self ×  m` (Featherstone's `crm`): the derivative of `m` moving with velocity `self`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// `self ×* f` (Featherstone's `crf`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// The power pairing `m · f = ω·n + v·f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }

    /// `[ω; v]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.w[0], self.w[1], self.w[2], self.v[0], self.v[1], self.v[2],
        )
    }

    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            w: Vector3::new(x[0], x[1], x[2]),
            v: Vector3::new(x[3], x[4], x[5]),
        }
    }

    /// The 6×6 matrix of `self ×` acting on `[ω; v]`.
    pub fn cross_motion_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let w = skew(&self.w);
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&self.v));
        m
    }

    /// The 6×6 matrix of `self ×*` acting on `[n; f]` (`= −(self ×)ᵀ`).
    pub fn cross_force_matrix(&self) -> Matrix6<f64> {
        -self.cross_motion_matrix().transpose()
    }
}

impl Force {
    pub const ZERO: Self = Self {
        n: Vector3::new(0.0, 0.0, 0.0),
        f: Vector3::new(0.0, 0.0, 0.0),
    };

    pub const fn new(n: Vector3<f64>, f: Vector3<f64>) -> Self {
        Self { n, f }
    }

    /// `[n; f]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.n[0], self.n[1], self.n[2], self.f[0], self.f[1], self.f[2],
        )
    }

    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            n: Vector3::new(x[0], x[1], x[2]),
            f: Vector3::new(x[3], x[4], x[5]),
        }
    }

    /// The 6×6 matrix of `u ↦ u ×* self` (Featherstone's `×̄*`), acting on motions `[ω; v]`.
    /// It is skew-symmetric.
    pub fn cross_bar_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let n = -skew(&self.n);
        let f = -skew(&self.f);
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&n);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&f);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&f);
        m
    }
}

macro_rules! vector_ops {
    ($t:ident, $a:ident, $b:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t {
                    $a: self.$a + o.$a,
                    $b: self.$b + o.$b,
                }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t {
                    $a: self.$a - o.$a,
                    $b: self.$b - o.$b,
                }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.$a += o.$a;
                self.$b += o.$b;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t {
                    $a: -self.$a,
                    $b: -self.$b,
                }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t {
                    $a: self.$a * s,
                    $b: self.$b * s,
                }
            }
        }
    };
}
vector_ops!(Motion, w, v);
vector_ops!(Force, n, f);

/// A rigid-body spatial inertia about the frame origin: mass `m` (kg), first moment
/// `h = m c` (kg·m, `c` the centre of mass) and rotational inertia `i` about the origin
/// (kg·m²). In this form inertias of bodies expressed in one frame simply add.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub h: Vector3<f64>,
    pub i: Matrix3<f64>,
}

impl Inertia {
    pub const ZERO: Self = Self {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From the mass, the centre of mass and the rotational inertia about the centre of mass
    /// (parallel axis theorem: `I_o = I_c − m [c]×²`).
    pub fn from_com(mass: f64, com: Vector3<f64>, i_com: Matrix3<f64>) -> Self {
        let c = skew(&com);
        Self {
            mass,
            h: com * mass,
            i: i_com - c * c * mass,
        }
    }

    /// The centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// The rotational inertia about the centre of mass.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = skew(&self.com());
        self.i + c * c * self.mass
    }

    /// The momentum `I m` of a body moving with `m`: `f = m v − h × ω`, `n = I ω + h × v`.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            n: self.i * m.w + self.h.cross(&m.v),
            f: m.v * self.mass - self.h.cross(&m.w),
        }
    }

    /// The same inertia expressed in the frame that `x` maps into (`x` maps coordinates of
    /// the inertia's frame into the new one).
    pub fn transformed(&self, x: &Se3) -> Inertia {
        // I' = R I Rᵀ − [y]×[t]× − [t]×[y]× − m [t]×² with y = R h, written with
        // [a]×[b]× = b aᵀ − (a·b) E so that no 3×3 product of skew matrices is formed.
        let t = &x.trans;
        let y = x.rot * self.h;
        let m = self.mass;
        let diag = 2.0 * y.dot(t) + m * t.dot(t);
        // R I Rᵀ is symmetric: form T = R I, then the six entries of T Rᵀ.
        let tr = x.rot * self.i;
        let r = &x.rot;
        let e = |a: usize, b: usize| {
            tr[(a, 0)] * r[(b, 0)] + tr[(a, 1)] * r[(b, 1)] + tr[(a, 2)] * r[(b, 2)]
                - t[a] * y[b]
                - y[a] * t[b]
                - m * t[a] * t[b]
        };
        let (i01, i02, i12) = (e(0, 1), e(0, 2), e(1, 2));
        let i = Matrix3::new(
            e(0, 0) + diag,
            i01,
            i02,
            i01,
            e(1, 1) + diag,
            i12,
            i02,
            i12,
            e(2, 2) + diag,
        );
        Inertia {
            mass: m,
            h: y + t * m,
            i,
        }
    }

    /// The 6×6 matrix acting on `[ω; v]`, giving `[n; f]`.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let h = skew(&self.h);
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&h);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-h));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        m
    }
}

impl Add for Inertia {
    type Output = Inertia;
    #[inline]
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i: self.i + o.i,
        }
    }
}

impl AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.i += o.i;
    }
}

/// A rigid transform (pose of a child frame in its parent): a point `p` of the child has
/// parent coordinates `rot p + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Se3 {
    pub const IDENTITY: Self = Self {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        trans: Vector3::new(0.0, 0.0, 0.0),
    };

    pub const fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    pub fn translation(t: Vector3<f64>) -> Self {
        Self::new(Matrix3::identity(), t)
    }

    /// A rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
    pub fn rotation(axis: &Vector3<f64>, angle: f64) -> Self {
        Self::new(rotation_matrix(axis, angle), Vector3::zeros())
    }

    pub fn rot_x(a: f64) -> Self {
        Self::rotation(&Vector3::x(), a)
    }

    pub fn rot_z(a: f64) -> Self {
        Self::rotation(&Vector3::z(), a)
    }

    /// URDF's fixed-axis roll-pitch-yaw: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rx = rotation_matrix(&Vector3::x(), rpy[0]);
        let ry = rotation_matrix(&Vector3::y(), rpy[1]);
        let rz = rotation_matrix(&Vector3::z(), rpy[2]);
        Self::new(rz * ry * rx, Vector3::from(xyz))
    }

    /// Roll, pitch, yaw of `rot` (the inverse of [`Se3::from_xyz_rpy`]).
    pub fn rpy(&self) -> [f64; 3] {
        let r = &self.rot;
        let pitch = (-r[(2, 0)]).atan2((r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt());
        if pitch.cos().abs() > 1e-9 {
            [
                r[(2, 1)].atan2(r[(2, 2)]),
                pitch,
                r[(1, 0)].atan2(r[(0, 0)]),
            ]
        } else {
            // Gimbal lock: roll folded into yaw.
            [0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)])]
        }
    }

    /// `self ∘ o`: first `o`, then `self` (child of a child).
    #[inline]
    pub fn compose(&self, o: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * o.rot,
            trans: self.rot * o.trans + self.trans,
        }
    }

    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// A motion given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot * m.w;
        Motion {
            w,
            v: self.rot * m.v + self.trans.cross(&w),
        }
    }

    /// A force given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.rot * f.f;
        Force {
            n: self.rot * f.n + self.trans.cross(&ff),
            f: ff,
        }
    }

    /// A point of the child frame in parent coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// Rotation matrix by `angle` about the unit vector `axis`.
pub fn rotation_matrix(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    // R = c E + s [a]× + (1 − c) a aᵀ (Rodrigues, with [a]×² = a aᵀ − E for a unit axis).
    let (s, c) = angle.sin_cos();
    let v = 1.0 - c;
    let (x, y, z) = (axis[0], axis[1], axis[2]);
    Matrix3::new(
        c + v * x * x,
        v * x * y - s * z,
        v * x * z + s * y,
        v * x * y + s * z,
        c + v * y * y,
        v * y * z - s * x,
        v * x * z - s * y,
        v * y * z + s * x,
        c + v * z * z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256;

    fn v3(r: &mut Xoshiro256) -> Vector3<f64> {
        Vector3::new(
            r.uniform_symmetric(1.0),
            r.uniform_symmetric(1.0),
            r.uniform_symmetric(1.0),
        )
    }

    fn pose(r: &mut Xoshiro256) -> Se3 {
        Se3::from_xyz_rpy(
            [
                r.uniform_symmetric(1.0),
                r.uniform_symmetric(1.0),
                r.uniform_symmetric(1.0),
            ],
            [
                r.uniform_symmetric(3.0),
                r.uniform_symmetric(1.5),
                r.uniform_symmetric(3.0),
            ],
        )
    }

    #[test]
    fn transforms_preserve_power_and_match_the_matrix_forms() {
        let mut r = Xoshiro256::from_seed(11);
        for _ in 0..200 {
            let x = pose(&mut r);
            let m = Motion::new(v3(&mut r), v3(&mut r));
            let f = Force::new(v3(&mut r), v3(&mut r));
            // Power is frame-independent.
            let p0 = m.dot(&f);
            let p1 = x.act_motion(&m).dot(&x.act_force(&f));
            assert!((p0 - p1).abs() < 1e-12);
            // Inverse round-trip.
            let back = x.inverse().act_motion(&x.act_motion(&m));
            assert!((back.to_vector() - m.to_vector()).norm() < 1e-12);
            // RPY round-trip.
            let y = Se3::from_xyz_rpy(x.trans.into(), x.rpy());
            assert!((y.rot - x.rot).norm() < 1e-12);
            // Cross products agree with their matrices.
            let m2 = Motion::new(v3(&mut r), v3(&mut r));
            let a = m.cross_motion(&m2).to_vector() - m.cross_motion_matrix() * m2.to_vector();
            let b = m.cross_force(&f).to_vector() - m.cross_force_matrix() * f.to_vector();
            let c = m2.cross_force(&f).to_vector() - f.cross_bar_matrix() * m2.to_vector();
            assert!(a.norm() < 1e-12 && b.norm() < 1e-12 && c.norm() < 1e-12);
            let cb = f.cross_bar_matrix();
            assert!((cb + cb.transpose()).norm() < 1e-15);
        }
    }

    #[test]
    fn inertia_transform_matches_momentum_transform() {
        let mut r = Xoshiro256::from_seed(12);
        for _ in 0..200 {
            let x = pose(&mut r);
            let a = v3(&mut r);
            let i_c =
                Matrix3::from_diagonal(&Vector3::new(1.0, 1.5, 2.0)) + (a * a.transpose()) * 0.1;
            let inertia = Inertia::from_com(2.0, v3(&mut r), i_c);
            let m = Motion::new(v3(&mut r), v3(&mut r));
            // h' = X* (I m) = (X I X⁻¹)(X m).
            let lhs = x.act_force(&inertia.apply(&m));
            let rhs = inertia.transformed(&x).apply(&x.act_motion(&m));
            assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-12);
            assert!(
                (inertia.matrix() * m.to_vector() - inertia.apply(&m).to_vector()).norm() < 1e-12
            );
            assert!((inertia.inertia_about_com() - i_c).norm() < 1e-12);
        }
    }
}
