//! The per-solve buffers of L programs solved in lockstep (the "data" of a solve; the
//! programs are the "model"), loaded from the programs and read back into answers.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::lanes::{dot, lane_of, Lanes};
use super::program::{DenseProgram, DenseSolution};
use super::super::status::Status;

/// The programs, interleaved (lane l holds program l): c, G row-major m × n, h, and the two
/// right-hand sides the starting point and every iteration reuse.
#[derive(Debug, Default)]
pub(super) struct Data<const L: usize> {
    pub(super) c: Vec<Lanes<L>>,
    pub(super) g: Vec<Lanes<L>>,
    pub(super) h: Vec<Lanes<L>>,
    /// −c.
    pub(super) neg_c: Vec<Lanes<L>>,
    pub(super) zeros_n: Vec<Lanes<L>>,
    pub(super) zeros_m: Vec<Lanes<L>>,
}

/// The iterate of the embedding (x, s, z; τ and κ live in the loop) and its scaled point
/// λ = W z = W⁻¹ s.
#[derive(Debug, Default)]
pub(super) struct Iterate<const L: usize> {
    pub(super) x: Vec<Lanes<L>>,
    pub(super) s: Vec<Lanes<L>>,
    pub(super) z: Vec<Lanes<L>>,
    pub(super) lambda: Vec<Lanes<L>>,
}

/// Nesterov–Todd scaling W: per non-negative row √(s/z); per second-order block its
/// normalised scaling point w̄ (w̄ᵀJw̄ = 1) in the rows, and η per block in `eta`.
#[derive(Debug, Default)]
pub(super) struct Scaling<const L: usize> {
    pub(super) w: Vec<Lanes<L>>,
    pub(super) eta: Vec<Lanes<L>>,
}

/// The factored Newton system and the buffers of its solves.
#[derive(Debug, Default)]
pub(super) struct Kkt<const L: usize> {
    /// W⁻¹ G, row-major m × n.
    pub(super) gs: Vec<Lanes<L>>,
    /// Upper factor R of Gᵀ W⁻² G = Rᵀ R, row-major n × n.
    pub(super) chol: Vec<Lanes<L>>,
    /// 1 / R_kk: the solves multiply instead of divide.
    pub(super) r_inv: Vec<Lanes<L>>,
    pub(super) tmp_m: Vec<Lanes<L>>,
    pub(super) tmp_m2: Vec<Lanes<L>>,
    pub(super) tmp_n: Vec<Lanes<L>>,
}

/// One Newton direction (Δx, Δz, Δs).
#[derive(Debug, Default)]
pub(super) struct Direction<const L: usize> {
    pub(super) dx: Vec<Lanes<L>>,
    pub(super) dz: Vec<Lanes<L>>,
    pub(super) ds: Vec<Lanes<L>>,
}

/// What one iteration computes besides its directions: the embedding's residuals, the
/// solution (x1, z1) of K [x1; z1] = [−c; h], the right-hand sides and the corrector's terms.
#[derive(Debug, Default)]
pub(super) struct Scratch<const L: usize> {
    /// r_x = Gᵀz + cτ, r_z = s + Gx − hτ.
    pub(super) rx: Vec<Lanes<L>>,
    pub(super) rz: Vec<Lanes<L>>,
    pub(super) x1: Vec<Lanes<L>>,
    pub(super) z1: Vec<Lanes<L>>,
    /// the starting point's dual solve writes its x here
    pub(super) xd: Vec<Lanes<L>>,
    pub(super) r1: Vec<Lanes<L>>,
    pub(super) r2: Vec<Lanes<L>>,
    pub(super) r4: Vec<Lanes<L>>,
    pub(super) wr4: Vec<Lanes<L>>,
    /// d_s of the predictor, then of the corrector
    pub(super) d_s: Vec<Lanes<L>>,
    pub(super) a1: Vec<Lanes<L>>,
    pub(super) a2: Vec<Lanes<L>>,
    pub(super) corr: Vec<Lanes<L>>,
}

/// The buffers of L programs solved in lockstep, lane l holding program l: the programs, the
/// iterate, the scaling, the factored system, the two directions (affine predictor and
/// combined) and the rest of an iteration's work, each its own struct so that a step borrows
/// the parts it reads and the parts it writes side by side.
#[derive(Debug, Default)]
pub(super) struct Work<const L: usize> {
    pub(super) data: Data<L>,
    pub(super) it: Iterate<L>,
    pub(super) scaling: Scaling<L>,
    pub(super) kkt: Kkt<L>,
    pub(super) affine: Direction<L>,
    pub(super) combined: Direction<L>,
    pub(super) scratch: Scratch<L>,
}

/// Each buffer cleared and sized to `len`.
fn size<const L: usize>(bufs: &mut [&mut Vec<Lanes<L>>], len: usize) {
    for v in bufs.iter_mut() {
        v.clear();
        v.resize(len, Lanes::default());
    }
}

impl<const L: usize> Work<L> {
    /// Sizes every buffer for `n` variables and `m` rows and copies the programs in, one per
    /// lane (all of the same shape).
    pub(super) fn load(&mut self, progs: &[&DenseProgram]) {
        debug_assert_eq!(progs.len(), L);
        self.size_for(progs[0].n, progs[0].m());
        let data = &mut self.data;
        for (l, p) in progs.iter().enumerate() {
            for (d, v) in data.c.iter_mut().zip(&p.c) {
                d.0[l] = *v;
            }
            for (d, v) in data.h.iter_mut().zip(&p.h) {
                d.0[l] = *v;
            }
            for (d, v) in data.g.iter_mut().zip(&p.g) {
                d.0[l] = *v;
            }
        }
    }

    /// Lane j takes lane `lanes[j]` of `from` (the last of them where j is beyond them): its
    /// program and its iterate (x, s, z), everything an iteration reads before it writes; the
    /// rest of the iteration's state is in the caller's [`super::ipm::Progress`].
    pub(super) fn take_lanes<const K: usize>(&mut self, from: &Work<K>, lanes: &[usize]) {
        let (n, m) = (from.data.c.len(), from.data.h.len());
        self.size_for(n, m);
        for j in 0..L {
            self.copy_lane(j, from, lanes[j.min(lanes.len() - 1)]);
        }
    }

    /// Lane `to` takes lane `l` of `from` (a batch of the same shape), as [`Self::take_lanes`]
    /// does for all of its lanes; the other lanes stay as they are.
    pub(super) fn copy_lane<const K: usize>(&mut self, to: usize, from: &Work<K>, l: usize) {
        let (d, f) = (&mut self.data, &from.data);
        let pairs = [
            (&mut d.c, &f.c),
            (&mut d.neg_c, &f.neg_c),
            (&mut d.g, &f.g),
            (&mut d.h, &f.h),
            (&mut self.it.x, &from.it.x),
            (&mut self.it.s, &from.it.s),
            (&mut self.it.z, &from.it.z),
        ];
        for (dst, src) in pairs {
            for (t, v) in dst.iter_mut().zip(src) {
                t.0[to] = v.0[l];
            }
        }
    }

    /// Every buffer cleared and sized for `n` variables and `m` rows.
    pub(super) fn size_for(&mut self, n: usize, m: usize) {
        let Work { data, it, scaling, kkt, affine, combined, scratch } = self;
        size(
            &mut [
                &mut it.x,
                &mut scratch.x1,
                &mut combined.dx,
                &mut affine.dx,
                &mut scratch.rx,
                &mut kkt.tmp_n,
                &mut scratch.r1,
                &mut data.neg_c,
                &mut data.zeros_n,
                &mut scratch.xd,
                &mut data.c,
            ],
            n,
        );
        size(
            &mut [
                &mut it.s,
                &mut it.z,
                &mut it.lambda,
                &mut scaling.w,
                &mut scratch.z1,
                &mut combined.dz,
                &mut combined.ds,
                &mut affine.dz,
                &mut affine.ds,
                &mut scratch.rz,
                &mut scratch.r4,
                &mut kkt.tmp_m,
                &mut kkt.tmp_m2,
                &mut scratch.d_s,
                &mut scratch.r2,
                &mut scratch.wr4,
                &mut scratch.a1,
                &mut scratch.a2,
                &mut scratch.corr,
                &mut data.zeros_m,
                &mut data.h,
            ],
            m,
        );
        // G and W⁻¹G, the largest, are written whole before they are read (the programs or
        // lanes loaded, every block's rows scaled): sized, not cleared
        for v in [&mut kkt.gs, &mut data.g] {
            v.resize(m * n, Lanes::default());
        }
        size(&mut [&mut kkt.chol], n * n);
        size(&mut [&mut kkt.r_inv], n);
        scaling.eta.clear();
    }
}

/// Lane l's iterate, scaled into the answer `status` stands for, into `out`.
pub(super) fn finish<const L: usize>(
    ws: &Work<L>,
    l: usize,
    tau: f64,
    status: Status,
    out: &mut DenseSolution,
) {
    out.status = Some(status);
    for v in [&mut out.x, &mut out.s, &mut out.z] {
        v.clear();
    }
    lane_of(&ws.it.x, l, &mut out.x);
    lane_of(&ws.it.s, l, &mut out.s);
    lane_of(&ws.it.z, l, &mut out.z);
    match status {
        Status::Optimal | Status::AlmostOptimal => {
            for v in out
                .x
                .iter_mut()
                .chain(out.s.iter_mut())
                .chain(out.z.iter_mut())
            {
                *v /= tau;
            }
        }
        Status::Infeasible | Status::AlmostInfeasible => {
            let k = -1.0 / dot(&ws.data.h, &ws.it.z).0[l];
            out.z.iter_mut().for_each(|v| *v *= k);
        }
        Status::Unbounded | Status::AlmostUnbounded => {
            let k = -1.0 / dot(&ws.data.c, &ws.it.x).0[l];
            out.x.iter_mut().for_each(|v| *v *= k);
        }
        _ => {}
    }
}
