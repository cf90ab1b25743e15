//! Grasp matrix G, hand Jacobian J, compliance K, the internal-force subspaces and the motions
//! they imply (SPEC §3, §4; Gabiccini & Bicchi eqs. 1–28).

use nalgebra::DMatrix as Mat;
use nalgebra::Vector3;

use super::contact::Contact;
use super::stiffness::Stiffness;
use crate::hand::HandPose;
use crate::linalg::{column_basis, null_space, pinv, rank, singular_values};

/// Grasp matrix G (6 × c): `G_i = [R_i B_f ; [p_i − o]× R_i B_f + R_i B_m]`, wrench = (force; moment
/// about the centre `o`), N and N·mm per unit contact component.
pub fn grasp_matrix(contacts: &[Contact], center: &Vector3<f64>) -> Mat<f64> {
    let c: usize = contacts.iter().map(|k| k.model.dims()).sum();
    let mut g = Mat::<f64>::zeros(6, c);
    let mut col = 0;
    for k in contacts {
        let r = k.point - center;
        for &(angular, axis) in k.model.components() {
            let d: Vector3<f64> = k.frame.column(axis).into_owned();
            let (f, m) = if angular {
                (Vector3::zeros(), d)
            } else {
                (d, r.cross(&d))
            };
            for i in 0..3 {
                g[(i, col)] = f[i];
                g[(3 + i, col)] = m[i];
            }
            col += 1;
        }
    }
    g
}

/// Hand Jacobian J (c × n): contact-frame components of the velocity of the finger point at
/// each contact, restricted to the model's constrained directions (SPEC §3). `limbs[i]` is the
/// limb carrying contact i. Units mm/rad (linear rows), 1 (angular rows).
pub fn hand_jacobian(pose: &HandPose, contacts: &[Contact], limbs: &[usize]) -> Mat<f64> {
    let n = pose.axis.len();
    let c: usize = contacts.iter().map(|k| k.model.dims()).sum();
    let mut j = Mat::<f64>::zeros(c, n);
    let mut row = 0;
    for (k, &limb) in contacts.iter().zip(limbs) {
        let cols = pose.point_jacobian(limb, &k.point);
        for &(angular, axis) in k.model.components() {
            let d = k.frame.column(axis);
            for (l, col) in cols.iter().enumerate() {
                let off = if angular { 3 } else { 0 };
                j[(row, l)] = d[0] * col[off] + d[1] * col[off + 1] + d[2] * col[off + 2];
            }
            row += 1;
        }
    }
    j
}

/// Why a grasp's matrices could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspMatricesError {
    #[error("J has {j_rows} rows, G has {g_cols} columns: one per contact force component each")]
    Shape { g_cols: usize, j_rows: usize },
    #[error("G or J holds a NaN or an infinity (a contact point or limb not finite)")]
    NotFinite,
    #[error("C_s + J C_q Jᵀ is not positive definite in double precision")]
    Compliance,
}

/// The grasp's matrices at one stiffness point: the immutable model of a grasp, shared by every
/// synergy subset.
#[derive(Debug, Clone)]
pub struct GraspMatrices {
    /// G, 6 × c.
    pub g: Mat<f64>,
    /// J, c × n.
    pub j: Mat<f64>,
    /// Structural stiffness k_stru, N/mm, and joint stiffness k_ss, N·mm/rad.
    pub k_stru: f64,
    pub k_ss: f64,
    /// K = (C_s + J C_q Jᵀ)⁻¹, c × c, N/mm.
    pub k: Mat<f64>,
    /// G_K^R = K Gᵀ (G K Gᵀ)⁻¹ (pseudo-inverse when rank G < 6), c × 6, formed as L (B⁺)ᵀ with
    /// K = L Lᵀ, B = Lᵀ Gᵀ.
    pub g_kr: Mat<f64>,
    /// F = (I − G_K^R G) K J, c × n, formed as L (I − Q Qᵀ) Lᵀ J (Q: orthonormal basis of
    /// range B), which keeps its columns in N(G) to rounding.
    pub f: Mat<f64>,
    /// A: orthonormal basis of N(G), c × h.
    pub a: Mat<f64>,
    /// P: orthonormal basis of N(G) ∩ N(Jᵀ), c × p (passive internal forces).
    pub p: Mat<f64>,
    pub rank_g: usize,
    /// e = rank F.
    pub e: usize,
    /// U_F: orthonormal basis of range F (c × e), and F's coordinates in it, U_Fᵀ F (e × n):
    /// F S = U_F (U_Fᵀ F S) up to F's dropped singular values, so E_s comes from the SVD of an
    /// e × s matrix instead of a c × s one, with the same singular values.
    range_f: Mat<f64>,
    coords_f: Mat<f64>,
    /// What bounds rank(U_Fᵀ F S) from below without an SVD (see
    /// [`Self::active_internal_forces_dim`]): σ_1 and σ_e of U_Fᵀ F, and N, an orthonormal
    /// basis of its null space (n × (n − e)).
    sigma_f: (f64, f64),
    null_f: Mat<f64>,
    /// Relative rank tolerance used for every rank decision here.
    pub rtol: f64,
}

impl GraspMatrices {
    /// Builds K, F and the subspaces from G, J and the stiffness point (SPEC §3–§4). An error
    /// when J does not have G's c rows, or when G or J hold a NaN or an infinity, or when
    /// C_s + J C_q Jᵀ cannot be factored.
    pub fn new(
        g: Mat<f64>,
        j: Mat<f64>,
        stiffness: Stiffness,
        rtol: f64,
    ) -> Result<GraspMatrices, GraspMatricesError> {
        let c = g.ncols();
        if j.nrows() != c {
            return Err(GraspMatricesError::Shape { g_cols: c, j_rows: j.nrows() });
        }
        let finite = |m: &Mat<f64>| (0..m.nrows()).all(|r| (0..m.ncols()).all(|k| m[(r, k)].is_finite()));
        if !(finite(&g) && finite(&j)) {
            return Err(GraspMatricesError::NotFinite);
        }
        let (k_stru, k_ss) = (stiffness.k_stru(), stiffness.k_ss());
        // C_s + J C_q Jᵀ is symmetric positive definite (C_s = I/k_stru > 0)
        let mut comp = &j * j.transpose() * (1.0 / k_ss);
        for i in 0..c {
            comp[(i, i)] += 1.0 / k_stru;
        }
        let k = comp
            .cholesky()
            .ok_or(GraspMatricesError::Compliance)?
            .inverse();
        // symmetrise against rounding
        let k = Mat::from_fn(c, c, |a, b| 0.5 * (k[(a, b)] + k[(b, a)]));
        // K = L Lᵀ and B = Lᵀ Gᵀ give G K Gᵀ = Bᵀ B, so G_K^R = K Gᵀ (Bᵀ B)⁺ = L (B⁺)ᵀ and
        // I − G_K^R G = L (I − Q Qᵀ) L⁻¹ with Q an orthonormal basis of range B: F = L (I − Q Qᵀ)
        // Lᵀ J. Formed so, F's columns lie in N(G) to rounding (G L (I − Q Qᵀ) = Bᵀ (I − Q Qᵀ)
        // = 0), where (G K Gᵀ)⁺ squares B's condition number and can leave 1e-8 of F outside
        // N(G) (the hammer grasp). B has rank G: its rank decision takes `rtol` as G's does.
        let l = k.clone().cholesky().ok_or(GraspMatricesError::Compliance)?.l();
        let b = l.transpose() * g.transpose();
        let q = column_basis(&b, rtol);
        let g_kr = &l * pinv(&b, rtol).transpose();
        let ltj = l.transpose() * &j;
        let f = &l * (&ltj - &q * (q.transpose() * &ltj));
        let a = null_space(&g, rtol);
        let p = null_space(&stack_rows(&g, &j.transpose().to_owned()), rtol);
        let rank_g = rank(&g, rtol);
        let range_f = column_basis(&f, rtol);
        let e = range_f.ncols();
        let coords_f = range_f.transpose() * &f;
        let sv = singular_values(&coords_f);
        let sigma_f = (sv.first().copied().unwrap_or(0.0), sv.get(e.max(1) - 1).copied().unwrap_or(0.0));
        let null_f = null_space(&coords_f, rtol);
        Ok(GraspMatrices {
            g,
            j,
            k_stru,
            k_ss,
            k,
            g_kr,
            f,
            a,
            p,
            rank_g,
            e,
            range_f,
            coords_f,
            sigma_f,
            null_f,
            rtol,
        })
    }

    /// c, the number of contact force components.
    pub fn c(&self) -> usize {
        self.g.ncols()
    }
    /// h = dim N(G).
    pub fn h(&self) -> usize {
        self.a.ncols()
    }
    /// p = dim N(G) ∩ N(Jᵀ).
    pub fn p(&self) -> usize {
        self.p.ncols()
    }

    /// C_q = I / k_ss, rad/(N·mm).
    pub fn c_q(&self) -> f64 {
        1.0 / self.k_ss
    }

    /// E_s = colbasis(F S) (c × e_s, orthonormal columns): the active internal forces of a
    /// synergy subset with synergy matrix `s` (n × s columns of S̃), alone (SPEC §4).
    pub fn active_internal_forces(&self, s: &Mat<f64>) -> Mat<f64> {
        if self.e == 0 {
            return Mat::zeros(self.c(), 0);
        }
        &self.range_f * column_basis(&(&self.coords_f * s), self.rtol)
    }

    /// ‖Nᵀ s_k‖² for each column s_k of `s` (n × k), N an orthonormal basis of N(U_Fᵀ F):
    /// how much of each synergy F does not see. A subset's sum is the ‖Nᵀ S‖²_F that
    /// [`Self::active_internal_forces_dim`] takes, so a sweep forms these for S̃ once per chunk
    /// of subsets, not a product per subset.
    pub fn null_spill(&self, s: &Mat<f64>) -> Vec<f64> {
        let ns = self.null_f.transpose() * s;
        (0..ns.ncols()).map(|k| ns.column(k).norm_squared()).collect()
    }

    /// e_s = rank F S, the number of columns [`Self::active_internal_forces`] gives, without
    /// its SVD where a bound settles that e_s = s (what a sweep needs of the subsets whose
    /// verdict a superset already decided); `spill` = ‖Nᵀ S‖²_F, the sum of
    /// [`Self::null_spill`] over S's columns.
    ///
    /// The bound: with C = U_Fᵀ F (e × n, singular values σ_1 ≥ … ≥ σ_e > 0) and N an
    /// orthonormal basis of N(C), every unit x has S x = N a + w with w ⊥ N(C), so
    /// ‖C S x‖ ≥ σ_e ‖w‖ ≥ σ_e √(1 − ‖Nᵀ S‖_F²) (S has orthonormal columns), while
    /// σ_max(C S) ≤ σ_1. Where that lower bound exceeds the rank tolerance times σ_1 ten times
    /// over, every singular value of C S, as the SVD computes it (to ~10⁻¹⁵ σ_1), is above the
    /// tolerance: e_s = s, the SVD's own decision. Otherwise the SVD decides.
    pub fn active_internal_forces_dim(&self, s: &Mat<f64>, spill: f64) -> usize {
        let cols = s.ncols();
        if self.e == 0 || cols == 0 {
            return 0;
        }
        if cols <= self.e {
            let (s1, se) = self.sigma_f;
            // 10⁻⁶ of slack for N's own rounding (≤ ε σ_1/σ_e ≈ 2·10⁻⁸ where the bound can hold)
            let lower = se * (1.0 - spill - 1e-6).max(0.0).sqrt();
            if lower > 10.0 * self.rtol * s1 {
                return cols;
            }
        }
        // the rank decision of `active_internal_forces` (the same SVD and tolerance), without
        // forming its basis
        rank(&(&self.coords_f * s), self.rtol)
    }

    /// The subspaces of a synergy subset with synergy matrix `s` (n × s columns of S̃).
    pub fn synergy_subspace(&self, s: &Mat<f64>) -> SynergySubspace {
        let e_s = self.active_internal_forces(s);
        let kjs = &self.k * &self.j * s;
        let kgt = &self.k * self.g.transpose();
        let (h, ns) = (self.h(), s.ncols());
        let mut q = Mat::<f64>::zeros(self.c(), h + ns + 6);
        for i in 0..self.c() {
            for a in 0..h {
                q[(i, a)] = self.a[(i, a)];
            }
            for a in 0..ns {
                q[(i, h + a)] = -kjs[(i, a)];
            }
            for a in 0..6 {
                q[(i, h + ns + a)] = kgt[(i, a)];
            }
        }
        let b = null_space(&q, self.rtol);
        let b1 = b.rows(0, h).into_owned();
        let b2 = b.rows(h, ns).into_owned();
        let b3 = b.rows(h + ns, 6).into_owned();
        let ab1 = &self.a * &b1;
        let e_s_null = column_basis(&ab1, self.rtol);
        let js_t = (&self.j * s).transpose().to_owned();
        let p_s = null_space(&stack_rows(&self.g, &js_t), self.rtol);
        SynergySubspace {
            s: s.clone(),
            e_s,
            e_s_null,
            ab1_pinv: pinv(&ab1, self.rtol),
            b2,
            b3,
            p_s,
        }
    }

    /// The motions that an internal force δf = E_s ŷ implies (SPEC §4, G-23…G-28).
    pub fn derived_motions(&self, sub: &SynergySubspace, y: &[f64]) -> DerivedMotions {
        assert_eq!(y.len(), sub.e_s.ncols(), "ŷ has e_s components");
        let yv = Mat::from_fn(y.len(), 1, |i, _| y[i]);
        let df = &sub.e_s * &yv;
        let coeff = &sub.ab1_pinv * &df;
        let d_sigma = &sub.b2 * &coeff;
        let d_xi = &sub.b3 * &coeff;
        let d_qr = &sub.s * &d_sigma;
        let proj = Mat::<f64>::identity(self.c(), self.c()) - &self.g_kr * &self.g;
        let d_tau = self.j.transpose() * &proj * &self.k * &self.j * &d_qr;
        let d_q = &d_qr - &d_tau * self.c_q();
        let d_eta = sub.s.transpose() * &d_tau;
        let col = |m: &Mat<f64>| (0..m.nrows()).map(|i| m[(i, 0)]).collect::<Vec<f64>>();
        DerivedMotions {
            d_f: col(&df),
            d_sigma: col(&d_sigma),
            d_q_r: col(&d_qr),
            d_xi_e: col(&d_xi),
            d_q: col(&d_q),
            d_tau: col(&d_tau),
            d_eta: col(&d_eta),
        }
    }
}

/// Internal-force subspaces of one synergy subset 𝒮 (SPEC §4).
#[derive(Debug, Clone)]
pub struct SynergySubspace {
    /// S, n × s.
    pub s: Mat<f64>,
    /// E_s = colbasis(F S), c × e_s: the active internal forces.
    pub e_s: Mat<f64>,
    /// E_s by the second route, colbasis(A B_s1) with B_s a basis of N([A, −K J S, K Gᵀ]).
    pub e_s_null: Mat<f64>,
    ab1_pinv: Mat<f64>,
    b2: Mat<f64>,
    b3: Mat<f64>,
    /// P_s: basis of N(G) ∩ N((J S)ᵀ), the passive (preload) internal forces.
    pub p_s: Mat<f64>,
}

impl SynergySubspace {
    /// e_s = rank F_s.
    pub fn e_s(&self) -> usize {
        self.e_s.ncols()
    }
    /// p_s = dim P_s.
    pub fn p_s(&self) -> usize {
        self.p_s.ncols()
    }
}

/// Motions implied by an internal force δf = E_s ŷ (SPEC §4), in the units of their symbols:
/// δf N; δσ, δq_r, δq rad; δξ_e (object displacement: mm, then rad); δτ, δη N·mm.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedMotions {
    pub d_f: Vec<f64>,
    pub d_sigma: Vec<f64>,
    pub d_q_r: Vec<f64>,
    pub d_xi_e: Vec<f64>,
    pub d_q: Vec<f64>,
    pub d_tau: Vec<f64>,
    pub d_eta: Vec<f64>,
}

/// [a; b], stacked by rows.
fn stack_rows(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    assert_eq!(a.ncols(), b.ncols());
    Mat::from_fn(a.nrows() + b.nrows(), a.ncols(), |i, j| {
        if i < a.nrows() {
            a[(i, j)]
        } else {
            b[(i - a.nrows(), j)]
        }
    })
}
