//! The control laws: one evaluation computes the torque and the derivatives of every
//! internal state from the inputs and the state at the same instant.
//!
//! Every law is written as `τ̄ = C0 q̇ + G0 + M0 v` with one `mass_and_bias` call (M0 and
//! C0 q̇ + G0 evaluated once), then saturated by (25). The acceleration command `v` is, per joint i:
//!
//! - ASTSMC (7): `v = q̈d − ħ1 ė − ℘̇ − k1 √L sig^½(s) − k2 L s − (L̇/L) s + δ`,
//!   `δ̇ = −k3 L sign(s) − k4 L² s`, `L̇` from (8) or (40) on ‖s‖;
//! - ASTSMCSC (29): the same in `s̄ = s − χ`, minus `a χ`; `L̇` from (30) or (40) on ‖s̄‖;
//!   `χ̇ = −a χ + τ̃` (printed) or `−a χ + M0⁻¹ τ̃`, with `τ̃ = τ − τ̄`;
//! - ANFTSMC (38): `s = e + l1 sig^β1(e) + l2 sig^β2(ė)`,
//!   `v = q̈d − |ė|^(2−β2) (1 + β1 l1 |e|^(β1−1)) sign(ė)/(β2 l2) − h s
//!   − (b̂0 + b̂1 ‖q‖ + b̂2 ‖q̇‖²) sign(s)`, `b̂̇_j = λ_j ‖s‖ ‖ė‖^(β2−1) (1, ‖q‖, ‖q̇‖²)_j`;
//! - ANSMC (39, read as in `docs/paper-notes.md`): `s = G (ė + ρ e)`,
//!   `v = q̈d − ρ ė + G (−ς1 s − δ̂ sign(s))`, `δ̂̇ = ς2 ‖G s‖`;
//! - CTC_PD: `v = q̈d − Kd ė − Kp e`.

use nalgebra::SVector;

use super::adaptive::l_dot;
use super::config::{ChiForm, ControllerConfig, Law};
use super::surface::surface;
use super::{Inputs, Output, State};
use crate::dynamics::Manipulator;
use crate::math::{norm, saturate, sig, sig_half, sign};

/// Evaluates the configured law at one instant. Pure: reads the state, returns the torque and
/// the state derivatives that [`super::Controller::advance`] integrates.
pub(crate) fn evaluate<const N: usize, M: Manipulator<N>>(
    cfg: &ControllerConfig<N>,
    nominal: &M,
    x: &State<N>,
    inp: &Inputs<N>,
) -> Output<N> {
    let e = inp.q - inp.q_ref;
    let de = inp.dq - inp.dq_ref;
    let (m0, base) = nominal.mass_and_bias(&inp.q, &inp.dq);
    let mut rate = State::<N>::zero();
    let mut v = SVector::<f64, N>::zeros();
    let mut l_rate = 0.0;
    let s_out;
    match cfg.law {
        Law::Astsmc | Law::Astsmcsc => {
            let compensated = cfg.law == Law::Astsmcsc;
            let st = &cfg.st;
            let (s, wp_dot) = surface(&cfg.surface, &e, &de);
            let sb = if compensated { s - x.chi } else { s };
            let l = x.l;
            l_rate = l_dot(st, l, norm(&sb));
            let sqrt_l = l.sqrt();
            let l_ratio = l_rate / l;
            for i in 0..N {
                let mut vi = inp.ddq_ref[i] - cfg.surface.hbar1[i] * de[i] - wp_dot[i];
                if compensated {
                    vi -= cfg.comp.a[i] * x.chi[i];
                }
                vi += -st.k1[i] * sqrt_l * sig_half(sb[i]) - st.k2[i] * l * sb[i] - l_ratio * sb[i]
                    + x.delta[i];
                v[i] = vi;
                rate.delta[i] = -st.k3[i] * l * sign(sb[i]) - st.k4[i] * l * l * sb[i];
            }
            rate.l = l_rate;
            s_out = sb;
        }
        Law::Anftsmc => {
            let p = &cfg.anftsmc;
            let mut s = SVector::<f64, N>::zeros();
            for i in 0..N {
                s[i] = e[i] + p.l1[i] * sig(e[i], p.beta1) + p.l2[i] * sig(de[i], p.beta2);
            }
            let nq = norm(&inp.q);
            let ndq = norm(&inp.dq);
            let ndq2 = ndq * ndq;
            let gain = x.b_hat[0] + x.b_hat[1] * nq + x.b_hat[2] * ndq2;
            for i in 0..N {
                let eq = de[i].abs().powf(2.0 - p.beta2)
                    * (1.0 + p.beta1 * p.l1[i] * e[i].abs().powf(p.beta1 - 1.0))
                    * sign(de[i])
                    / (p.beta2 * p.l2[i]);
                v[i] = inp.ddq_ref[i] - eq - p.h[i] * s[i] - gain * sign(s[i]);
            }
            let common = norm(&s) * norm(&de).powf(p.beta2 - 1.0);
            rate.b_hat = [
                p.lambda0 * common,
                p.lambda1 * common * nq,
                p.lambda2 * common * ndq2,
            ];
            s_out = s;
        }
        Law::Ansmc => {
            let p = &cfg.ansmc;
            let mut s = SVector::<f64, N>::zeros();
            for i in 0..N {
                s[i] = p.g[i] * (de[i] + p.rho[i] * e[i]);
            }
            // ‖s Gᵀ‖ with G diagonal: the norm of G s.
            let ngs = norm(&s.component_mul(&p.g));
            for i in 0..N {
                v[i] = inp.ddq_ref[i] - p.rho[i] * de[i]
                    + p.g[i] * (-p.varsigma1[i] * s[i] - x.delta[i] * sign(s[i]));
                rate.delta[i] = p.varsigma2[i] * ngs;
            }
            s_out = s;
        }
        Law::CtcPd => {
            let p = &cfg.ctc;
            for i in 0..N {
                v[i] = inp.ddq_ref[i] - p.kd[i] * de[i] - p.kp[i] * e[i];
            }
            // Reported only: the paper's surface (2), to compare with the SMC laws.
            s_out = surface(&cfg.surface, &e, &de).0;
        }
    }
    let tau_cmd = base + m0 * v;
    let mut tau = tau_cmd;
    for i in 0..N {
        tau[i] = saturate(tau_cmd[i], cfg.limits.tau_min[i], cfg.limits.tau_max[i]);
    }
    if cfg.law == Law::Astsmcsc {
        let tau_tilde = tau - tau_cmd;
        let drive = match cfg.comp.form {
            ChiForm::Printed => tau_tilde,
            // M0 is symmetric positive definite for a physical nominal model; if it is not,
            // NaN makes the next step fail with a reason instead of integrating garbage.
            ChiForm::M0Scaled => {
                if tau_tilde.iter().all(|&t| t == 0.0) {
                    tau_tilde
                } else {
                    match m0.cholesky() {
                        Some(ch) => ch.solve(&tau_tilde),
                        None => SVector::repeat(f64::NAN),
                    }
                }
            }
        };
        for i in 0..N {
            rate.chi[i] = -cfg.comp.a[i] * x.chi[i] + drive[i];
        }
    }
    Output {
        tau,
        tau_cmd,
        e,
        de,
        s: s_out,
        l_dot: l_rate,
        rate,
        epoch: 0,
    }
}
