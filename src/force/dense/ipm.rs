//! The interior-point iterations: homogeneous self-dual embedding, Mehrotra predictor and
//! corrector, step to the boundary, stopping verdicts (see the module doc of `dense`).

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::cones::*;
use super::lanes::*;
use super::program::{Block, DenseSolution};
use super::super::settings::SolverSettings;
use super::work::{finish, Work};
use super::super::status::Status;

/// The interior-point iterations of L programs of one shape (`blocks`, `n` variables) loaded
/// in `ws`, lane l's answer into `outs[l]` when it finishes.
#[inline(always)]
pub(super) fn run<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &SolverSettings,
    outs: &mut [DenseSolution],
) {
    let m = ws.h.len();
    let degree: usize = blocks.iter().map(|b| b.degree()).sum();
    let mut done = [false; L];
    let mut iters = [0u32; L];
    reject_non_finite(ws, &mut done, outs);
    start(blocks, n, m, ws, &mut done, outs);
    if done.iter().all(|&d| d) {
        return;
    }
    let (mut tau, mut kappa) = (Lanes::<L>::splat(1.0), Lanes::<L>::splat(1.0));
    // lanes whose last step could not be taken: judged at the top of the next iteration
    let mut stalled = [false; L];

    for it in 0..=st.max_iter {
        let (rt, mu) = residuals(ws, n, tau, kappa, degree);
        let judged = Judged { n, tau, kappa, st, it };
        let mut relaxed = judged.verdicts(ws, &stalled, &mut iters, &mut done, outs);
        if done.iter().all(|&d| d) {
            return;
        }
        let ok = ws.nt_scaling(blocks);
        judged.give_up(ws, ok, &mut done, &mut relaxed, outs);
        let mut lambda = std::mem::take(&mut ws.lambda);
        ws.apply_w(blocks, &ws.z, &mut lambda, false);
        let ok = ws.factor(blocks, n, m);
        judged.give_up(ws, ok, &mut done, &mut relaxed, outs);
        if done.iter().all(|&d| d) {
            ws.lambda = lambda;
            return;
        }
        let (alpha, dtau, dkappa) = advance(blocks, n, m, ws, &lambda, rt, mu, tau, kappa);
        // a finished lane does not move
        let alpha = Lanes::select(done, Lanes::default(), (alpha * 0.99).map(|a| a.min(1.0)));
        for l in 0..L {
            if done[l] {
                continue;
            }
            let a = alpha.0[l];
            for j in 0..n {
                ws.x[j].0[l] += a * ws.dx[j].0[l];
            }
            for i in 0..m {
                ws.s[i].0[l] += a * ws.ds[i].0[l];
                ws.z[i].0[l] += a * ws.dz[i].0[l];
            }
            tau.0[l] += a * dtau.0[l];
            kappa.0[l] += a * dkappa.0[l];
            stalled[l] = !(tau.0[l].is_finite() && kappa.0[l].is_finite()) || a < 1e-12;
        }
        ws.lambda = lambda;
    }
}

/// A lane ends: its answer out, its iterate frozen from then on.
#[inline(always)]
fn end_lane<const L: usize>(
    ws: &Work<L>,
    l: usize,
    status: Status,
    tau: f64,
    it: u32,
    out: &mut DenseSolution,
    done: &mut bool,
) {
    finish(ws, l, tau, status, out);
    out.iterations = it;
    *done = true;
}

/// Ends every lane whose program holds a NaN or an infinity (setup error).
#[inline(always)]
fn reject_non_finite<const L: usize>(
    ws: &Work<L>,
    done: &mut Mask<L>,
    outs: &mut [DenseSolution],
) {
    for l in 0..L {
        let finite = |v: &[Lanes<L>]| v.iter().all(|x| x.0[l].is_finite());
        if !(finite(&ws.g) && finite(&ws.h) && finite(&ws.c)) {
            end_lane(ws, l, Status::SetupError, 1.0, 0, &mut outs[l], &mut done[l]);
        }
    }
}

/// The starting point: W = I; x = argmin ‖Gx − h‖, s = h − Gx; z = least-norm solution of
/// Gᵀz = −c; then both pushed into the cone's interior. A lane whose normal equations cannot
/// be factored ends with a numerical error.
#[inline(always)]
fn start<const L: usize>(
    blocks: &[Block],
    n: usize,
    m: usize,
    ws: &mut Work<L>,
    done: &mut Mask<L>,
    outs: &mut [DenseSolution],
) {
    ws.w.iter_mut().for_each(|v| *v = Lanes::splat(1.0));
    ws.eta.clear();
    ws.eta.extend(
        blocks
            .iter()
            .filter(|b| matches!(b, Block::Soc(_)))
            .map(|_| Lanes::splat(1.0)),
    );
    // with W = I the SOC w̄ must be e
    for (b, o) in block_rows(blocks) {
        if let Block::Soc(k) = b {
            ws.w[o] = Lanes::splat(1.0);
            ws.w[o + 1..o + k]
                .iter_mut()
                .for_each(|v| *v = Lanes::default());
        }
    }
    let ok = ws.factor(blocks, n, m);
    for l in 0..L {
        if !ok[l] && !done[l] {
            end_lane(ws, l, Status::NumericalError, 1.0, 0, &mut outs[l], &mut done[l]);
        }
    }
    if done.iter().all(|&d| d) {
        return;
    }
    let zeros_n = std::mem::take(&mut ws.zeros_n);
    let zeros_m = std::mem::take(&mut ws.zeros_m);
    let mut neg_c = std::mem::take(&mut ws.neg_c);
    let mut xd = std::mem::take(&mut ws.xd);
    let mut x = std::mem::take(&mut ws.x);
    let mut z = std::mem::take(&mut ws.z);
    let h = std::mem::take(&mut ws.h);
    ws.solve_kkt(blocks, n, &zeros_n, &h, &mut x, &mut z, 2);
    // [0 Gᵀ; G −I][x; z] = [0; h] gives Gᵀz = 0, Gx − z = h: x least squares, s = −z = h − Gx
    let mut s = std::mem::take(&mut ws.s);
    for i in 0..m {
        s[i] = -z[i];
    }
    for (a, v) in neg_c.iter_mut().zip(&ws.c) {
        *a = -*v;
    }
    ws.solve_kkt(blocks, n, &neg_c, &zeros_m, &mut xd, &mut z, 2);
    ws.h = h;
    ws.zeros_n = zeros_n;
    ws.zeros_m = zeros_m;
    ws.xd = xd;
    ws.neg_c = neg_c;
    for (u, scale) in [(&mut s, norm(&ws.h)), (&mut z, norm(&ws.c))] {
        let lo = min_eig(blocks, u);
        let push = lo.test(scale.map(|v| v.max(1.0)) * 1e-8, |a, b| a <= b);
        add_identity(blocks, u, Lanes::select(push, 1.0 - lo, Lanes::default()));
    }
    ws.x = x;
    ws.s = s;
    ws.z = z;
}

/// One iteration's iterate as the stopping rules see it.
struct Judged<'a, const L: usize> {
    n: usize,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    st: &'a SolverSettings,
    it: u32,
}

impl<const L: usize> Judged<'_, L> {
    /// Ends the lanes whose iterate is optimal or a certificate, those that stalled at the
    /// last step (on the 100× looser verdict) and, at the last iteration, every lane. Returns
    /// the looser verdicts when they were needed.
    #[inline(always)]
    fn verdicts(
        &self,
        ws: &Work<L>,
        stalled: &Mask<L>,
        iters: &mut [u32; L],
        done: &mut Mask<L>,
        outs: &mut [DenseSolution],
    ) -> Option<[Option<Status>; L]> {
        let (n, tau, kappa, st, it) = (self.n, self.tau, self.kappa, self.st, self.it);
        let verdict = assess(ws, n, tau, st, 1.0);
        // the 100× looser verdict, only when a lane needs it (same iterate until the step)
        let needs_relaxed = it == st.max_iter || (0..L).any(|l| stalled[l] && !done[l]);
        let relaxed = needs_relaxed.then(|| assess(ws, n, tau, st, 100.0));
        for l in 0..L {
            if done[l] {
                continue;
            }
            if stalled[l] {
                // judge the iterate just reached, with its own residuals and τ
                let status = match relaxed {
                    Some(r) if tau.0[l].is_finite() && kappa.0[l].is_finite() => {
                        r[l].unwrap_or(Status::InsufficientProgress)
                    }
                    _ => Status::InsufficientProgress,
                };
                end_lane(ws, l, status, tau.0[l], iters[l], &mut outs[l], &mut done[l]);
                continue;
            }
            iters[l] = it;
            if let Some(status) = verdict[l] {
                end_lane(ws, l, status, tau.0[l], it, &mut outs[l], &mut done[l]);
            } else if it == st.max_iter {
                let status = relaxed.and_then(|r| r[l]).unwrap_or(Status::MaxIterations);
                end_lane(ws, l, status, tau.0[l], it, &mut outs[l], &mut done[l]);
            }
        }
        relaxed
    }

    /// A step that cannot be taken (`ok` false in a lane): the lane ends, accepting the
    /// iterate if it meets 100× looser tolerances.
    #[inline(always)]
    fn give_up(
        &self,
        ws: &Work<L>,
        ok: Mask<L>,
        done: &mut Mask<L>,
        relaxed: &mut Option<[Option<Status>; L]>,
        outs: &mut [DenseSolution],
    ) {
        for l in 0..L {
            if !ok[l] && !done[l] {
                let r = *relaxed.get_or_insert_with(|| assess(ws, self.n, self.tau, self.st, 100.0));
                let status = r[l].unwrap_or(Status::NumericalError);
                end_lane(ws, l, status, self.tau.0[l], self.it, &mut outs[l], &mut done[l]);
            }
        }
    }
}

/// The Mehrotra predictor and corrector from the scaled point λ: the direction into ws.dx,
/// ws.ds, ws.dz and (step length to the boundary, Δτ, Δκ) per lane.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn advance<const L: usize>(
    blocks: &[Block],
    n: usize,
    m: usize,
    ws: &mut Work<L>,
    lambda: &[Lanes<L>],
    rt: Lanes<L>,
    mu: Lanes<L>,
    tau: Lanes<L>,
    kappa: Lanes<L>,
) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
    // [x1; z1] solves K [x1; z1] = [−c; h]
    let (mut x1, mut z1) = (std::mem::take(&mut ws.x1), std::mem::take(&mut ws.z1));
    let neg_c = std::mem::take(&mut ws.neg_c);
    let h = std::mem::take(&mut ws.h);
    ws.solve_kkt(blocks, n, &neg_c, &h, &mut x1, &mut z1, 1);
    ws.neg_c = neg_c;
    ws.h = h;
    let denom = kappa - tau * (dot(&ws.c, &x1) + dot(&ws.h, &z1));

    let step = Step {
        blocks,
        n,
        lambda,
        x1: &x1,
        z1: &z1,
        rt,
        tau,
        kappa,
        denom,
    };

    // predictor
    let mut d_s = std::mem::take(&mut ws.d_s);
    jordan_product(blocks, lambda, lambda, &mut d_s);
    d_s.iter_mut().for_each(|v| *v = -*v);
    let (mut dx_a, mut dz_a, mut ds_a) = (
        std::mem::take(&mut ws.dx_a),
        std::mem::take(&mut ws.dz_a),
        std::mem::take(&mut ws.ds_a),
    );
    let (dtau_a, dkappa_a) =
        // the predictor only sets the centring and the second-order term: no refinement
        step.direction(ws, 1, Lanes::splat(1.0), &d_s, -tau * kappa, &mut dx_a, &mut dz_a, &mut ds_a);
    let alpha_a = step.to_boundary(ws, &ds_a, &dz_a, dtau_a, dkappa_a, 1.0);
    let sigma = alpha_a.map(|a| (1.0 - a).clamp(0.0, 1.0).powi(3));

    // corrector: d_s = −λ∘λ + σμe − (W⁻¹Δs_a)∘(WΔz_a)
    let mut a1 = std::mem::take(&mut ws.a1);
    let mut a2 = std::mem::take(&mut ws.a2);
    let mut corr = std::mem::take(&mut ws.corr);
    ws.apply_w(blocks, &ds_a, &mut a1, true);
    ws.apply_w(blocks, &dz_a, &mut a2, false);
    jordan_product(blocks, &a1, &a2, &mut corr);
    add_identity(blocks, &mut d_s, sigma * mu);
    for i in 0..m {
        d_s[i] -= corr[i];
    }
    ws.a1 = a1;
    ws.a2 = a2;
    let r5 = -tau * kappa + sigma * mu - dtau_a * dkappa_a;
    let (mut dx, mut dz, mut ds) = (
        std::mem::take(&mut ws.dx),
        std::mem::take(&mut ws.dz),
        std::mem::take(&mut ws.ds),
    );
    let (dtau, dkappa) = step.direction(ws, 2, 1.0 - sigma, &d_s, r5, &mut dx, &mut dz, &mut ds);
    let alpha = step.to_boundary(ws, &ds, &dz, dtau, dkappa, f64::INFINITY);
    ws.corr = corr;
    ws.x1 = x1;
    ws.z1 = z1;
    ws.d_s = d_s;
    ws.dx_a = dx_a;
    ws.dz_a = dz_a;
    ws.ds_a = ds_a;
    ws.dx = dx;
    ws.dz = dz;
    ws.ds = ds;
    (alpha, dtau, dkappa)
}

/// What one iteration's Newton directions share: the scaled point λ, the solution (x1, z1) of
/// K [x1; z1] = [−c; h], r_τ, τ, κ and the denominator of Δτ.
pub(super) struct Step<'a, const L: usize> {
    blocks: &'a [Block],
    n: usize,
    lambda: &'a [Lanes<L>],
    x1: &'a [Lanes<L>],
    z1: &'a [Lanes<L>],
    rt: Lanes<L>,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    denom: Lanes<L>,
}

impl<const L: usize> Step<'_, L> {
    /// One Newton direction for a given centring: η (residual reduction), d_s, r5; returns
    /// (Δτ, Δκ).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn direction(
        &self,
        ws: &mut Work<L>,
        passes: usize,
        eta: Lanes<L>,
        d_s: &[Lanes<L>],
        r5: Lanes<L>,
        dx: &mut [Lanes<L>],
        dz: &mut [Lanes<L>],
        ds: &mut [Lanes<L>],
    ) -> (Lanes<L>, Lanes<L>) {
        let (blocks, n, m, tau) = (self.blocks, self.n, ws.h.len(), self.tau);
        let mut r4 = std::mem::take(&mut ws.r4);
        jordan_divide(blocks, self.lambda, d_s, &mut r4);
        let mut r1 = std::mem::take(&mut ws.r1);
        let mut r2 = std::mem::take(&mut ws.r2);
        let mut wr4 = std::mem::take(&mut ws.wr4);
        for (a, v) in r1.iter_mut().zip(&ws.rx) {
            *a = -eta * *v;
        }
        ws.apply_w(blocks, &r4, &mut wr4, false);
        for i in 0..m {
            r2[i] = -eta * ws.rz[i] - wr4[i];
        }
        let r3 = -eta * self.rt;
        ws.solve_kkt(blocks, n, &r1, &r2, dx, dz, passes);
        let dtau = (r5 - tau * r3 + tau * (dot(&ws.c, dx) + dot(&ws.h, dz))) / self.denom;
        for j in 0..n {
            dx[j] += dtau * self.x1[j];
        }
        for i in 0..m {
            dz[i] += dtau * self.z1[i];
        }
        // ds from the linearised primal residual, G dx + ds − h dτ = −η r_z, exactly (not
        // from W (r4 − W dz): with extreme scalings that loses the primal residual)
        for i in 0..m {
            ds[i] = -eta * ws.rz[i] - dot(&ws.g[i * n..(i + 1) * n], dx) + ws.h[i] * dtau;
        }
        let dkappa = r3 - dot(&ws.c, dx) - dot(&ws.h, dz);
        ws.r4 = r4;
        ws.r1 = r1;
        ws.r2 = r2;
        ws.wr4 = wr4;
        (dtau, dkappa)
    }

    /// The step to the boundary of the cone along (ds, dz, Δτ, Δκ), capped at `cap`, per lane.
    #[inline(always)]
    pub(super) fn to_boundary(
        &self,
        ws: &Work<L>,
        ds: &[Lanes<L>],
        dz: &[Lanes<L>],
        dtau: Lanes<L>,
        dkappa: Lanes<L>,
        cap: f64,
    ) -> Lanes<L> {
        let blocks = self.blocks;
        let mut alpha = max_step(blocks, &ws.s, ds, cap).min(max_step(blocks, &ws.z, dz, cap));
        for l in 0..L {
            if dtau.0[l] < 0.0 {
                alpha.0[l] = alpha.0[l].min(-self.tau.0[l] / dtau.0[l]);
            }
            if dkappa.0[l] < 0.0 {
                alpha.0[l] = alpha.0[l].min(-self.kappa.0[l] / dkappa.0[l]);
            }
        }
        alpha
    }
}

/// The embedding's residuals into ws.rx = Gᵀz + cτ, ws.rz = s + Gx − hτ; returns
/// (r_τ = κ + cᵀx + hᵀz, μ = (sᵀz + τκ)/(degree + 1)).
#[inline(always)]
pub(super) fn residuals<const L: usize>(
    ws: &mut Work<L>,
    n: usize,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    degree: usize,
) -> (Lanes<L>, Lanes<L>) {
    let m = ws.h.len();
    for j in 0..n {
        ws.rx[j] = ws.c[j] * tau;
    }
    for i in 0..m {
        let row = &ws.g[i * n..(i + 1) * n];
        let zi = ws.z[i];
        for j in 0..n {
            ws.rx[j] += row[j] * zi;
        }
        ws.rz[i] = ws.s[i] + dot(row, &ws.x) - ws.h[i] * tau;
    }
    let rt = kappa + dot(&ws.c, &ws.x) + dot(&ws.h, &ws.z);
    let mu = (dot(&ws.s, &ws.z) + tau * kappa) / (degree as f64 + 1.0);
    (rt, mu)
}

/// Per lane, whether the current iterate (residuals in ws) is optimal or a certificate, with
/// the tolerances multiplied by `relax` (> 1 gives the "almost" statuses). Normalisations as
/// clarabel's: primal residual by max(1, ‖h‖ + ‖x‖ + ‖s‖), dual by max(1, ‖c‖ + ‖x‖ + ‖z‖).
#[inline(always)]
pub(super) fn assess<const L: usize>(
    ws: &Work<L>,
    n: usize,
    tau: Lanes<L>,
    st: &SolverSettings,
    relax: f64,
) -> [Option<Status>; L] {
    let m = ws.h.len();
    let (nx, ns, nz) = (norm(&ws.x) / tau, norm(&ws.s) / tau, norm(&ws.z) / tau);
    let cx = dot(&ws.c, &ws.x);
    let hz = dot(&ws.h, &ws.z);
    let pres = norm(&ws.rz) / tau;
    let dres = norm(&ws.rx) / tau;
    let (nh, nc) = (norm(&ws.h), norm(&ws.c));
    // certificates: Gᵀz = 0, hᵀz < 0 (primal infeasible); Gx + s = 0, cᵀx < 0 (unbounded)
    // Gᵀz = r_x − cτ and Gx + s = r_z + hτ, from the residuals already formed
    let mut gz = Lanes::<L>::default();
    for j in 0..n {
        let v = ws.rx[j] - ws.c[j] * tau;
        gz += v * v;
    }
    let gz = gz.sqrt();
    let mut gxs = Lanes::<L>::default();
    for i in 0..m {
        let v = ws.rz[i] + ws.h[i] * tau;
        gxs += v * v;
    }
    let gxs = gxs.sqrt();
    let almost = relax > 1.0;
    let mut out = [None; L];
    for l in 0..L {
        let (pcost, dcost) = (cx.0[l] / tau.0[l], -hz.0[l] / tau.0[l]);
        let gap = (pcost - dcost).abs();
        let gap_ok = gap <= relax * st.tol_gap_abs
            || gap <= relax * st.tol_gap_rel * pcost.abs().min(dcost.abs());
        if pres.0[l] <= relax * st.tol_feas * (1.0 + nh.0[l] + nx.0[l] + ns.0[l])
            && dres.0[l] <= relax * st.tol_feas * (1.0 + nc.0[l] + nx.0[l] + nz.0[l])
            && gap_ok
        {
            out[l] = Some(if almost {
                Status::AlmostOptimal
            } else {
                Status::Optimal
            });
        } else if hz.0[l] < 0.0 && gz.0[l] / -hz.0[l] <= relax * st.tol_infeas * nc.0[l].max(1.0) {
            out[l] = Some(if almost {
                Status::AlmostInfeasible
            } else {
                Status::Infeasible
            });
        } else if cx.0[l] < 0.0 && gxs.0[l] / -cx.0[l] <= relax * st.tol_infeas * nh.0[l].max(1.0) {
            out[l] = Some(if almost {
                Status::AlmostUnbounded
            } else {
                Status::Unbounded
            });
        }
    }
    out
}
