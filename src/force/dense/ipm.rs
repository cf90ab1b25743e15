//! The interior-point iterations: homogeneous self-dual embedding, Mehrotra predictor and
//! corrector, step to the boundary, stopping verdicts (see the module doc of `dense`).

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::cones::*;
use super::lanes::*;
use super::program::{Block, DenseSolution};
use super::super::settings::SolverSettings;
use super::work::{finish, Data, Direction, Iterate, Kkt, Scaling, Scratch, Work};
use super::super::status::Status;

/// What a lane carries from one iteration to the next besides its iterate in `Work`: τ, κ,
/// whether its last step could not be taken (judged at the top of the next iteration), the
/// last iteration judged, the iteration it runs next and whether it has ended. Lanes of one
/// batch may be at different iterations (gathered from several batches).
#[derive(Debug, Clone, Copy)]
pub(super) struct Progress<const L: usize> {
    pub(super) tau: Lanes<L>,
    pub(super) kappa: Lanes<L>,
    pub(super) stalled: Mask<L>,
    pub(super) iters: [u32; L],
    pub(super) next: [u32; L],
    pub(super) done: Mask<L>,
}

impl<const L: usize> Default for Progress<L> {
    fn default() -> Self {
        Progress {
            tau: Lanes::splat(1.0),
            kappa: Lanes::splat(1.0),
            stalled: [false; L],
            iters: [0; L],
            next: [0; L],
            done: [false; L],
        }
    }
}

impl<const L: usize> Progress<L> {
    /// Every lane ended: a batch with no program in it yet.
    pub(super) fn empty() -> Progress<L> {
        Progress { done: [true; L], ..Progress::default() }
    }

    /// Lane j takes lane `lanes[j]` of `from`, as [`Work::take_lanes`] does; the lanes beyond
    /// them (padding) are ended, so they answer nothing.
    pub(super) fn take_lanes<const K: usize>(from: &Progress<K>, lanes: &[usize]) -> Progress<L> {
        let mut p = Progress::empty();
        for j in 0..L {
            p.copy_lane(j, from, lanes[j.min(lanes.len() - 1)]);
            p.done[j] = j >= lanes.len();
        }
        p
    }

    /// Lane `to` takes lane `l` of `from`, ended or not as it is there.
    pub(super) fn copy_lane<const K: usize>(&mut self, to: usize, from: &Progress<K>, l: usize) {
        self.tau.0[to] = from.tau.0[l];
        self.kappa.0[to] = from.kappa.0[l];
        self.stalled[to] = from.stalled[l];
        self.iters[to] = from.iters[l];
        self.next[to] = from.next[l];
        self.done[to] = from.done[l];
    }

    /// How many lanes have not ended.
    pub(super) fn running(&self) -> usize {
        self.done.iter().filter(|&&d| !d).count()
    }
}

/// The interior-point iterations of L programs of one shape (`blocks`, `n` variables) loaded
/// in `ws`, lane l's answer into `outs[owner[l]]` when it finishes: from the starting point
/// (`fresh`, `p` fresh), or each lane from its iteration `p.next` with its iterate in `ws`
/// and the rest in `p`. With `hand_off` > 0, returns true as soon as an iteration's verdicts
/// leave at most `hand_off` lanes running, for the caller to finish them elsewhere (each lane's arithmetic
/// is its own, so where it runs and beside which lanes changes no bit); false when all have
/// ended.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn run<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &SolverSettings,
    outs: &mut [DenseSolution],
    owner: &[usize; L],
    p: &mut Progress<L>,
    fresh: bool,
    hand_off: usize,
) -> bool {
    let m = ws.data.h.len();
    let degree: usize = blocks.iter().map(|b| b.degree()).sum();
    let mut outs = Outs { outs, owner };
    if fresh {
        reject_non_finite(ws, &mut p.done, &mut outs);
        start(blocks, n, m, ws, &mut p.done, &mut outs);
    }
    let Progress { tau, kappa, stalled, iters, next, done } = p;

    loop {
        if done.iter().all(|&d| d) {
            return false;
        }
        let (rt, mu) = residuals(ws, n, *tau, *kappa, degree);
        let judged = Judged { n, tau: *tau, kappa: *kappa, st, it: *next };
        let mut relaxed = judged.verdicts(ws, stalled, iters, done, &mut outs);
        let running = done.iter().filter(|&&d| !d).count();
        if running == 0 {
            return false;
        }
        // handed on before the iteration's work, once the verdicts have ended the lanes that
        // converged: the lanes resume here, their residuals and verdicts formed again the same
        if running <= hand_off {
            return true;
        }
        let ok = ws.scaling.update(blocks, &ws.it.s, &ws.it.z);
        judged.give_up(ws, ok, done, &mut relaxed, &mut outs);
        ws.scaling.apply(blocks, &ws.it.z, &mut ws.it.lambda, false);
        let ok = ws.kkt.factor(&ws.scaling, &ws.data.g, blocks, n, m);
        judged.give_up(ws, ok, done, &mut relaxed, &mut outs);
        if done.iter().all(|&d| d) {
            return false;
        }
        let (alpha, dtau, dkappa) = advance(blocks, n, m, ws, rt, mu, *tau, *kappa);
        // a finished lane does not move
        let alpha = Lanes::select(*done, Lanes::default(), (alpha * 0.99).map(|a| a.min(1.0)));
        // every lane at once, a finished one selected as it was (its direction may hold
        // anything): each moving lane's x + α dx is the one it takes alone
        let (it, d) = (&mut ws.it, &ws.combined);
        for (x, dx) in it.x.iter_mut().zip(&d.dx) {
            *x = Lanes::select(*done, *x, *x + alpha * *dx);
        }
        for (s, ds) in it.s.iter_mut().zip(&d.ds) {
            *s = Lanes::select(*done, *s, *s + alpha * *ds);
        }
        for (z, dz) in it.z.iter_mut().zip(&d.dz) {
            *z = Lanes::select(*done, *z, *z + alpha * *dz);
        }
        for l in 0..L {
            if done[l] {
                continue;
            }
            let a = alpha.0[l];
            tau.0[l] += a * dtau.0[l];
            kappa.0[l] += a * dkappa.0[l];
            stalled[l] = !(tau.0[l].is_finite() && kappa.0[l].is_finite()) || a < 1e-12;
        }
        for v in next.iter_mut() {
            *v += 1;
        }
    }
}

/// Where each lane's answer goes: `outs[owner[l]]`.
struct Outs<'a, const L: usize> {
    outs: &'a mut [DenseSolution],
    owner: &'a [usize; L],
}

impl<const L: usize> Outs<'_, L> {
    #[inline(always)]
    fn of(&mut self, l: usize) -> &mut DenseSolution {
        &mut self.outs[self.owner[l]]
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
    outs: &mut Outs<L>,
) {
    for l in 0..L {
        let finite = |v: &[Lanes<L>]| v.iter().all(|x| x.0[l].is_finite());
        if !done[l] && !(finite(&ws.data.g) && finite(&ws.data.h) && finite(&ws.data.c)) {
            end_lane(ws, l, Status::SetupError, 1.0, 0, outs.of(l), &mut done[l]);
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
    outs: &mut Outs<L>,
) {
    let sc = &mut ws.scaling;
    sc.w.iter_mut().for_each(|v| *v = Lanes::splat(1.0));
    sc.eta.clear();
    sc.eta.extend(
        blocks
            .iter()
            .filter(|b| matches!(b, Block::Soc(_)))
            .map(|_| Lanes::splat(1.0)),
    );
    // with W = I the SOC w̄ must be e
    for (b, o) in block_rows(blocks) {
        if let Block::Soc(k) = b {
            sc.w[o] = Lanes::splat(1.0);
            sc.w[o + 1..o + k]
                .iter_mut()
                .for_each(|v| *v = Lanes::default());
        }
    }
    let ok = ws.kkt.factor(&ws.scaling, &ws.data.g, blocks, n, m);
    for l in 0..L {
        if !ok[l] && !done[l] {
            end_lane(ws, l, Status::NumericalError, 1.0, 0, outs.of(l), &mut done[l]);
        }
    }
    if done.iter().all(|&d| d) {
        return;
    }
    let Work { data, it, scaling, kkt, scratch, .. } = ws;
    kkt.solve(scaling, blocks, n, &data.zeros_n, &data.h, &mut it.x, &mut it.z, 2);
    // [0 Gᵀ; G −I][x; z] = [0; h] gives Gᵀz = 0, Gx − z = h: x least squares, s = −z = h − Gx
    for i in 0..m {
        it.s[i] = -it.z[i];
    }
    for (a, v) in data.neg_c.iter_mut().zip(&data.c) {
        *a = -*v;
    }
    kkt.solve(scaling, blocks, n, &data.neg_c, &data.zeros_m, &mut scratch.xd, &mut it.z, 2);
    for (u, scale) in [(&mut it.s, norm(&data.h)), (&mut it.z, norm(&data.c))] {
        let lo = min_eig(blocks, u);
        let push = lo.test(scale.map(|v| v.max(1.0)) * 1e-8, |a, b| a <= b);
        add_identity(blocks, u, Lanes::select(push, 1.0 - lo, Lanes::default()));
    }
}

/// One iteration's iterate as the stopping rules see it.
struct Judged<'a, const L: usize> {
    n: usize,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    st: &'a SolverSettings,
    /// Each lane's iteration.
    it: [u32; L],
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
        outs: &mut Outs<L>,
    ) -> Option<[Option<Status>; L]> {
        let (n, tau, kappa, st) = (self.n, self.tau, self.kappa, self.st);
        let verdict = assess(ws, n, tau, st, 1.0);
        // the 100× looser verdict, only when a lane needs it (same iterate until the step)
        let needs_relaxed = (0..L).any(|l| !done[l] && (stalled[l] || self.it[l] == st.max_iter));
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
                end_lane(ws, l, status, tau.0[l], iters[l], outs.of(l), &mut done[l]);
                continue;
            }
            let it = self.it[l];
            iters[l] = it;
            if let Some(status) = verdict[l] {
                end_lane(ws, l, status, tau.0[l], it, outs.of(l), &mut done[l]);
            } else if it == st.max_iter {
                let status = relaxed.and_then(|r| r[l]).unwrap_or(Status::MaxIterations);
                end_lane(ws, l, status, tau.0[l], it, outs.of(l), &mut done[l]);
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
        outs: &mut Outs<L>,
    ) {
        for l in 0..L {
            if !ok[l] && !done[l] {
                let r = *relaxed.get_or_insert_with(|| assess(ws, self.n, self.tau, self.st, 100.0));
                let status = r[l].unwrap_or(Status::NumericalError);
                end_lane(ws, l, status, self.tau.0[l], self.it[l], outs.of(l), &mut done[l]);
            }
        }
    }
}

/// The Mehrotra predictor and corrector from the scaled point λ: the direction into
/// `ws.combined` and (step length to the boundary, Δτ, Δκ) per lane.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn advance<const L: usize>(
    blocks: &[Block],
    n: usize,
    m: usize,
    ws: &mut Work<L>,
    rt: Lanes<L>,
    mu: Lanes<L>,
    tau: Lanes<L>,
    kappa: Lanes<L>,
) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
    let Work { data, it, scaling, kkt, affine, combined, scratch } = ws;
    // [x1; z1] solves K [x1; z1] = [−c; h]
    let Scratch { x1, z1, d_s, a1, a2, corr, .. } = scratch;
    kkt.solve(scaling, blocks, n, &data.neg_c, &data.h, x1, z1, 1);
    let denom = kappa - tau * (dot(&data.c, x1) + dot(&data.h, z1));

    let step = Step {
        blocks,
        n,
        lambda: &it.lambda,
        x1,
        z1,
        rt,
        tau,
        kappa,
        denom,
    };
    let mut rhs = Rhs {
        r1: &mut scratch.r1,
        r2: &mut scratch.r2,
        r4: &mut scratch.r4,
        wr4: &mut scratch.wr4,
        rx: &scratch.rx,
        rz: &scratch.rz,
    };

    // predictor
    jordan_product(blocks, &it.lambda, &it.lambda, d_s);
    d_s.iter_mut().for_each(|v| *v = -*v);
    let (dtau_a, dkappa_a) =
        // the predictor only sets the centring and the second-order term: no refinement
        step.direction(kkt, scaling, data, &mut rhs, 1, Lanes::splat(1.0), d_s, -tau * kappa, affine);
    let alpha_a = step.to_boundary(it, affine, dtau_a, dkappa_a, 1.0);
    let sigma = alpha_a.map(|a| (1.0 - a).clamp(0.0, 1.0).powi(3));

    // corrector: d_s = −λ∘λ + σμe − (W⁻¹Δs_a)∘(WΔz_a)
    scaling.apply(blocks, &affine.ds, a1, true);
    scaling.apply(blocks, &affine.dz, a2, false);
    jordan_product(blocks, a1, a2, corr);
    add_identity(blocks, d_s, sigma * mu);
    for i in 0..m {
        d_s[i] -= corr[i];
    }
    let r5 = -tau * kappa + sigma * mu - dtau_a * dkappa_a;
    let (dtau, dkappa) = step.direction(kkt, scaling, data, &mut rhs, 2, 1.0 - sigma, d_s, r5, combined);
    let alpha = step.to_boundary(it, combined, dtau, dkappa, f64::INFINITY);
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

/// The right-hand sides of a direction's Newton system, and the residuals they are made of.
pub(super) struct Rhs<'a, const L: usize> {
    r1: &'a mut [Lanes<L>],
    r2: &'a mut [Lanes<L>],
    r4: &'a mut [Lanes<L>],
    wr4: &'a mut [Lanes<L>],
    rx: &'a [Lanes<L>],
    rz: &'a [Lanes<L>],
}

impl<const L: usize> Step<'_, L> {
    /// One Newton direction for a given centring: η (residual reduction), d_s, r5; into `out`,
    /// returning (Δτ, Δκ).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn direction(
        &self,
        kkt: &mut Kkt<L>,
        scaling: &Scaling<L>,
        data: &Data<L>,
        rhs: &mut Rhs<'_, L>,
        passes: usize,
        eta: Lanes<L>,
        d_s: &[Lanes<L>],
        r5: Lanes<L>,
        out: &mut Direction<L>,
    ) -> (Lanes<L>, Lanes<L>) {
        let (blocks, n, m, tau) = (self.blocks, self.n, data.h.len(), self.tau);
        let Direction { dx, dz, ds } = out;
        jordan_divide(blocks, self.lambda, d_s, rhs.r4);
        for (a, v) in rhs.r1.iter_mut().zip(rhs.rx) {
            *a = -eta * *v;
        }
        scaling.apply(blocks, rhs.r4, rhs.wr4, false);
        for i in 0..m {
            rhs.r2[i] = -eta * rhs.rz[i] - rhs.wr4[i];
        }
        let r3 = -eta * self.rt;
        kkt.solve(scaling, blocks, n, rhs.r1, rhs.r2, dx, dz, passes);
        let dtau = (r5 - tau * r3 + tau * (dot(&data.c, dx) + dot(&data.h, dz))) / self.denom;
        for j in 0..n {
            dx[j] += dtau * self.x1[j];
        }
        for i in 0..m {
            dz[i] += dtau * self.z1[i];
        }
        // ds from the linearised primal residual, G dx + ds − h dτ = −η r_z, exactly (not
        // from W (r4 − W dz): with extreme scalings that loses the primal residual)
        for i in 0..m {
            ds[i] = -eta * rhs.rz[i] - dot(&data.g[i * n..(i + 1) * n], dx) + data.h[i] * dtau;
        }
        let dkappa = r3 - dot(&data.c, dx) - dot(&data.h, dz);
        (dtau, dkappa)
    }

    /// The step to the boundary of the cone along (ds, dz, Δτ, Δκ), capped at `cap`, per lane.
    #[inline(always)]
    pub(super) fn to_boundary(
        &self,
        it: &Iterate<L>,
        d: &Direction<L>,
        dtau: Lanes<L>,
        dkappa: Lanes<L>,
        cap: f64,
    ) -> Lanes<L> {
        let blocks = self.blocks;
        let mut alpha = max_step(blocks, &it.s, &d.ds, cap).min(max_step(blocks, &it.z, &d.dz, cap));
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

/// The embedding's residuals into ws.scratch: r_x = Gᵀz + cτ, r_z = s + Gx − hτ; returns
/// (r_τ = κ + cᵀx + hᵀz, μ = (sᵀz + τκ)/(degree + 1)).
#[inline(always)]
pub(super) fn residuals<const L: usize>(
    ws: &mut Work<L>,
    n: usize,
    tau: Lanes<L>,
    kappa: Lanes<L>,
    degree: usize,
) -> (Lanes<L>, Lanes<L>) {
    let (d, it, sc) = (&ws.data, &ws.it, &mut ws.scratch);
    let m = d.h.len();
    for j in 0..n {
        sc.rx[j] = d.c[j] * tau;
    }
    add_weighted_rows(|i| it.z[i], m, &d.g, n, &mut sc.rx);
    for i in 0..m {
        sc.rz[i] = it.s[i] + dot(&d.g[i * n..(i + 1) * n], &it.x) - d.h[i] * tau;
    }
    let rt = kappa + dot(&d.c, &it.x) + dot(&d.h, &it.z);
    let mu = (dot(&it.s, &it.z) + tau * kappa) / (degree as f64 + 1.0);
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
    let (d, it, sc) = (&ws.data, &ws.it, &ws.scratch);
    let m = d.h.len();
    let (nx, ns, nz) = (norm(&it.x) / tau, norm(&it.s) / tau, norm(&it.z) / tau);
    let cx = dot(&d.c, &it.x);
    let hz = dot(&d.h, &it.z);
    let pres = norm(&sc.rz) / tau;
    let dres = norm(&sc.rx) / tau;
    let (nh, nc) = (norm(&d.h), norm(&d.c));
    // certificates: Gᵀz = 0, hᵀz < 0 (primal infeasible); Gx + s = 0, cᵀx < 0 (unbounded)
    // Gᵀz = r_x − cτ and Gx + s = r_z + hτ, from the residuals already formed
    let mut gz = Lanes::<L>::default();
    for j in 0..n {
        let v = sc.rx[j] - d.c[j] * tau;
        gz += v * v;
    }
    let gz = gz.sqrt();
    let mut gxs = Lanes::<L>::default();
    for i in 0..m {
        let v = sc.rz[i] + d.h[i] * tau;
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
