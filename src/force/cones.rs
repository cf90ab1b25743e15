//! Contact cones (SPEC §2; Han, Trinkle & Li eqs. 4–17) as second-order cones, their margins,
//! and their log-det barriers through exponential cones.

use std::borrow::Cow;

use super::program::{Affine, ConeProgram};
use super::contact_model::ContactModel;

/// The largest friction coefficient μ, and torsional coefficient μ_t (mm), a contact may have:
/// far above any real material, and low enough that the cones stay well scaled for the solvers
/// (μ = 1e300 leaves them nothing but rounding).
pub const MAX_FRICTION: f64 = 1e3;

/// A friction coefficient out of (0, [`MAX_FRICTION`]].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{symbol} must be > 0 and at most {max}, got {value}", max = MAX_FRICTION)]
pub struct FrictionError {
    /// "μ" or "μ_t".
    pub symbol: &'static str,
    pub value: f64,
}

/// The one rule for friction coefficients: μ (and μ_t, mm) finite, > 0, at most
/// [`MAX_FRICTION`].
pub fn check_friction(symbol: &'static str, value: f64) -> Result<(), FrictionError> {
    if value > 0.0 && value <= MAX_FRICTION {
        Ok(())
    } else {
        Err(FrictionError { symbol, value })
    }
}

/// The friction cone of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactCone {
    pub model: ContactModel,
    /// μ.
    pub mu: f64,
    /// μ_t, mm (soft fingers).
    pub mu_torsion: f64,
}

impl ContactCone {
    pub fn dims(&self) -> usize {
        self.model.dims()
    }
}

/// Cone margin of a contact force `f` (its block, components as in SPEC §1): the smallest
/// eigenvalue of Han's LMI matrix P_i (SPEC §2):
/// FPC f_n; PCWF μ f_n − ‖f_t‖; SFCE f_n − ‖(f_x/μ, f_y/μ, m_n/μ_t)‖;
/// SFCL μ f_n − (μ/μ_t)|m_n| − ‖f_t‖ (the smaller of its two cones' margins).
/// Positive iff f is strictly inside the cone.
pub fn cone_margin(cone: &ContactCone, f: &[f64]) -> f64 {
    let (mu, mt) = (cone.mu, cone.mu_torsion);
    match cone.model {
        ContactModel::Fpc => f[0],
        ContactModel::Pcwf => mu * f[2] - f[0].hypot(f[1]),
        ContactModel::Sfce => {
            f[2] - ((f[0] / mu).powi(2) + (f[1] / mu).powi(2) + (f[3] / mt).powi(2)).sqrt()
        }
        ContactModel::Sfcl => mu * f[2] - (mu / mt) * f[3].abs() - f[0].hypot(f[1]),
    }
}

/// Adds "cone margin ≥ t" for one contact whose components are the affine expressions `f`
/// (`t` None: plain membership, the margin 0; subtracting 0 would change no bit).
pub(crate) fn add_margin(prog: &mut ConeProgram, cone: &ContactCone, f: &[Affine], t: Option<&Affine>) {
    let (mu, mt) = (cone.mu, cone.mu_torsion);
    let before = prog.n_rows();
    match cone.model {
        ContactModel::Fpc => prog.nonneg([minus(Cow::Borrowed(&f[0]), t)]),
        ContactModel::Pcwf => {
            let head = minus(Cow::Owned(f[2].clone().scaled(mu)), t);
            prog.soc([&*head, &f[0], &f[1]]);
        }
        ContactModel::Sfce => {
            let head = minus(Cow::Borrowed(&f[2]), t);
            let scaled = |k: usize, by: f64| f[k].clone().scaled(1.0 / by);
            prog.soc([&*head, &scaled(0, mu), &scaled(1, mu), &scaled(3, mt)]);
        }
        ContactModel::Sfcl => {
            for sign in [1.0, -1.0] {
                let a = f[2].clone().scaled(mu).plus(sign * mu / mt, &f[3]);
                prog.soc([&*minus(Cow::Owned(a), t), &f[0], &f[1]]);
            }
        }
    }
    debug_assert_eq!(prog.n_rows() - before, margin_rows(cone), "margin_rows counts these rows");
}

/// How many rows [`add_margin`] adds for `cone`.
pub(crate) fn margin_rows(cone: &ContactCone) -> usize {
    match cone.model {
        ContactModel::Fpc => 1,
        ContactModel::Pcwf => 3,
        ContactModel::Sfce => 4,
        ContactModel::Sfcl => 6,
    }
}

/// a − t, copied only where there is a t to subtract.
fn minus<'a>(a: Cow<'a, Affine>, t: Option<&Affine>) -> Cow<'a, Affine> {
    match t {
        Some(t) => Cow::Owned(a.into_owned().plus(-1.0, t)),
        None => a,
    }
}

/// log det P_i of a contact force, evaluated directly (−∞ outside the open cone).
pub fn log_det(cone: &ContactCone, f: &[f64]) -> f64 {
    let (mu, mt) = (cone.mu, cone.mu_torsion);
    let ln = |v: f64| if v > 0.0 { v.ln() } else { f64::NEG_INFINITY };
    match cone.model {
        ContactModel::Fpc => ln(f[0]),
        ContactModel::Pcwf => {
            let a = mu * f[2];
            let t2 = f[0] * f[0] + f[1] * f[1];
            if a <= 0.0 {
                f64::NEG_INFINITY
            } else {
                ln(a) + ln(a * a - t2)
            }
        }
        ContactModel::Sfce => {
            let v2 = (f[0] / mu).powi(2) + (f[1] / mu).powi(2) + (f[3] / mt).powi(2);
            if f[2] <= 0.0 {
                f64::NEG_INFINITY
            } else {
                2.0 * ln(f[2]) + ln(f[2] * f[2] - v2)
            }
        }
        ContactModel::Sfcl => {
            let t2 = f[0] * f[0] + f[1] * f[1];
            [1.0, -1.0]
                .iter()
                .map(|s| {
                    let a = mu * f[2] + s * mu / mt * f[3];
                    if a <= 0.0 {
                        f64::NEG_INFINITY
                    } else {
                        ln(a) + ln(a * a - t2)
                    }
                })
                .sum()
        }
    }
}

/// Adds variables' rows so that the returned affine expression L satisfies L ≤ log det P_i
/// (tight at the optimum when L is maximized). `next_var` allocates a fresh variable index.
///
/// PCWF: log det = log(μ f_n) + log(μ²f_n² − ‖f_t‖²), and μ²f_n² − ‖f_t‖² ≥ s² ⇔
/// ‖(f_t, s)‖ ≤ μ f_n; so L = u₁ + 2u₂ with (u₁, 1, μ f_n), (u₂, 1, s) exponential.
/// SFCE: eigenvalues f_n (twice), f_n ± ‖v‖: L = 2u₁ + 2u₂, u₁ ≤ log f_n, u₂ ≤ log s,
/// ‖(v, s)‖ ≤ f_n. SFCL: its two 3×3 blocks, each as PCWF with a = μ f_n ± (μ/μ_t) m_n.
/// FPC: L = u ≤ log f_n.
pub(crate) fn add_log_det(
    prog: &mut ConeProgram,
    cone: &ContactCone,
    f: &[Affine],
    next_var: &mut dyn FnMut() -> usize,
) -> Affine {
    let n = prog.n_vars();
    let (mu, mt) = (cone.mu, cone.mu_torsion);
    let one = Affine::constant(n, 1.0);
    let log_of =
        |prog: &mut ConeProgram, arg: Affine, next_var: &mut dyn FnMut() -> usize| -> Affine {
            let u = Affine::var(n, next_var());
            prog.exp(u.clone(), one.clone(), arg);
            u
        };
    // one "a (a² − ‖w‖²)" block: log a + 2 log s, ‖(w, s)‖ ≤ a
    let block = |prog: &mut ConeProgram,
                 a: Affine,
                 w: &[Affine],
                 weight_a: f64,
                 next_var: &mut dyn FnMut() -> usize|
     -> Affine {
        let s = Affine::var(n, next_var());
        let mut rows = vec![a.clone()];
        rows.extend(w.iter().cloned());
        rows.push(s.clone());
        prog.soc(rows);
        let ua = log_of(prog, a, next_var);
        let us = log_of(prog, s, next_var);
        ua.scaled(weight_a).plus(2.0, &us)
    };
    match cone.model {
        ContactModel::Fpc => log_of(prog, f[0].clone(), next_var),
        ContactModel::Pcwf => block(
            prog,
            f[2].clone().scaled(mu),
            &[f[0].clone(), f[1].clone()],
            1.0,
            next_var,
        ),
        ContactModel::Sfce => {
            let w = [
                f[0].clone().scaled(1.0 / mu),
                f[1].clone().scaled(1.0 / mu),
                f[3].clone().scaled(1.0 / mt),
            ];
            block(prog, f[2].clone(), &w, 2.0, next_var)
        }
        ContactModel::Sfcl => {
            let mut total = Affine::zero(n);
            for sign in [1.0, -1.0] {
                let a = f[2].clone().scaled(mu).plus(sign * mu / mt, &f[3]);
                let l = block(prog, a, &[f[0].clone(), f[1].clone()], 1.0, next_var);
                total = total.plus(1.0, &l);
            }
            total
        }
    }
}
