//! The per-solve buffers of L programs solved in lockstep (the "data" of a solve; the
//! programs are the "model"), loaded from the programs and read back into answers.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use super::lanes::{dot, lane_of, Lanes};
use super::program::{DenseProgram, DenseSolution};
use super::super::status::Status;

/// The buffers of L programs solved in lockstep, lane l holding program l.
#[derive(Debug, Default)]
pub(super) struct Work<const L: usize> {
    // the programs, interleaved: G row-major m × n
    pub(super) c: Vec<Lanes<L>>,
    pub(super) g: Vec<Lanes<L>>,
    pub(super) h: Vec<Lanes<L>>,
    pub(super) x: Vec<Lanes<L>>,
    pub(super) s: Vec<Lanes<L>>,
    pub(super) z: Vec<Lanes<L>>,
    pub(super) lambda: Vec<Lanes<L>>,
    /// Nesterov–Todd scaling: per non-negative row √(s/z); per second-order block its
    /// normalised scaling point w̄ (w̄ᵀJw̄ = 1) in the rows, and η per block in `eta`.
    pub(super) w: Vec<Lanes<L>>,
    pub(super) eta: Vec<Lanes<L>>,
    /// W⁻¹ G, row-major m × n.
    pub(super) gs: Vec<Lanes<L>>,
    /// Upper factor R of Gᵀ W⁻² G = Rᵀ R, row-major n × n.
    pub(super) chol: Vec<Lanes<L>>,
    /// 1 / R_kk: the solves multiply instead of divide.
    pub(super) r_inv: Vec<Lanes<L>>,
    /// Householder QR of W⁻¹G, column-major.
    pub(super) qr: Vec<Lanes<L>>,
    pub(super) x1: Vec<Lanes<L>>,
    pub(super) z1: Vec<Lanes<L>>,
    pub(super) dx: Vec<Lanes<L>>,
    pub(super) dz: Vec<Lanes<L>>,
    pub(super) ds: Vec<Lanes<L>>,
    pub(super) dx_a: Vec<Lanes<L>>,
    pub(super) dz_a: Vec<Lanes<L>>,
    pub(super) ds_a: Vec<Lanes<L>>,
    pub(super) rx: Vec<Lanes<L>>,
    pub(super) rz: Vec<Lanes<L>>,
    pub(super) r4: Vec<Lanes<L>>,
    pub(super) tmp_m: Vec<Lanes<L>>,
    pub(super) tmp_m2: Vec<Lanes<L>>,
    pub(super) tmp_n: Vec<Lanes<L>>,
    pub(super) d_s: Vec<Lanes<L>>,
    // right-hand sides and products of one iteration, kept so a solve allocates nothing
    pub(super) r1: Vec<Lanes<L>>,
    pub(super) r2: Vec<Lanes<L>>,
    pub(super) wr4: Vec<Lanes<L>>,
    pub(super) a1: Vec<Lanes<L>>,
    pub(super) a2: Vec<Lanes<L>>,
    pub(super) corr: Vec<Lanes<L>>,
    pub(super) neg_c: Vec<Lanes<L>>,
    pub(super) zeros_n: Vec<Lanes<L>>,
    pub(super) zeros_m: Vec<Lanes<L>>,
    pub(super) xd: Vec<Lanes<L>>,
}

impl<const L: usize> Work<L> {
    /// Sizes every buffer for `n` variables and `m` rows and copies the programs in, one per
    /// lane (all of the same shape).
    pub(super) fn load(&mut self, progs: &[&DenseProgram]) {
        debug_assert_eq!(progs.len(), L);
        let (n, m) = (progs[0].n, progs[0].m());
        for v in [
            &mut self.x,
            &mut self.x1,
            &mut self.dx,
            &mut self.dx_a,
            &mut self.rx,
            &mut self.tmp_n,
            &mut self.r1,
            &mut self.neg_c,
            &mut self.zeros_n,
            &mut self.xd,
            &mut self.c,
        ] {
            v.clear();
            v.resize(n, Lanes::default());
        }
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.lambda,
            &mut self.w,
            &mut self.z1,
            &mut self.dz,
            &mut self.ds,
            &mut self.dz_a,
            &mut self.ds_a,
            &mut self.rz,
            &mut self.r4,
            &mut self.tmp_m,
            &mut self.tmp_m2,
            &mut self.d_s,
            &mut self.r2,
            &mut self.wr4,
            &mut self.a1,
            &mut self.a2,
            &mut self.corr,
            &mut self.zeros_m,
            &mut self.h,
        ] {
            v.clear();
            v.resize(m, Lanes::default());
        }
        for v in [&mut self.gs, &mut self.g] {
            v.clear();
            v.resize(m * n, Lanes::default());
        }
        self.chol.clear();
        self.chol.resize(n * n, Lanes::default());
        self.r_inv.clear();
        self.r_inv.resize(n, Lanes::default());
        self.eta.clear();
        for (l, p) in progs.iter().enumerate() {
            for (d, v) in self.c.iter_mut().zip(&p.c) {
                d.0[l] = *v;
            }
            for (d, v) in self.h.iter_mut().zip(&p.h) {
                d.0[l] = *v;
            }
            for (d, v) in self.g.iter_mut().zip(&p.g) {
                d.0[l] = *v;
            }
        }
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
    lane_of(&ws.x, l, &mut out.x);
    lane_of(&ws.s, l, &mut out.s);
    lane_of(&ws.z, l, &mut out.z);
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
            let k = -1.0 / dot(&ws.h, &ws.z).0[l];
            out.z.iter_mut().for_each(|v| *v *= k);
        }
        Status::Unbounded | Status::AlmostUnbounded => {
            let k = -1.0 / dot(&ws.c, &ws.x).0[l];
            out.x.iter_mut().for_each(|v| *v *= k);
        }
        _ => {}
    }
}
