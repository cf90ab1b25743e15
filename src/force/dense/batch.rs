//! Solving one program or many: programs of one shape grouped into lockstep batches of
//! [`LANES`] (or a padded batch of [`FEW`]), and the AVX2 copy of the iterations chosen at run
//! time.

use super::ipm::{run, Progress};
use super::program::{Block, DenseProgram, DenseSolution};
use super::super::settings::SolverSettings;
use super::work::Work;

/// Programs solved side by side by [`solve_many`]: two 256-bit vector registers of four f64
/// (eight lanes measured 4 % faster than four on the sweep: two independent chains per step).
pub const LANES: usize = 8;

/// Per-solve buffers (the "data" of a solve; the program is the "model"), for one program
/// ([`solve`]) and for [`LANES`] programs in lockstep ([`solve_many`]).
#[derive(Debug, Default)]
pub struct DenseWorkspace {
    one: Work<1>,
    /// A group's last two to four programs.
    few: Work<FEW>,
    many: Work<LANES>,
    /// Programs of [`solve_many`] by shape, reused.
    order: Vec<usize>,
    /// Solutions of the lanes (the callers' lent in, those of padding lanes kept here).
    lanes_few: [DenseSolution; FEW],
    lanes_many: [DenseSolution; LANES],
    /// Batches of [`LANES`] whose last programs were finished in a narrower one.
    narrowed: u64,
}

impl DenseWorkspace {
    /// How many batches of [`LANES`] programs handed their last [`FEW`] or fewer still running
    /// to a narrower batch (see [`solve_many`]), since the workspace was made.
    pub fn narrowed(&self) -> u64 {
        self.narrowed
    }
}

/// The lanes of a small batch: what is left of a shape after its batches of [`LANES`].
const FEW: usize = 4;

/// Solves `p` (see the module doc). Never panics on the problem's account: a failure is a status.
pub fn solve(
    p: &DenseProgram,
    ws: &mut DenseWorkspace,
    settings: &SolverSettings,
    out: &mut DenseSolution,
) {
    ws.one.load(&[p]);
    let one = std::slice::from_mut(out);
    run_fastest(&p.blocks, p.n, &mut ws.one, settings, one, &mut Progress::default(), None, 0);
}

/// Solves every program of `progs` into `outs` (same order), those of the same shape [`LANES`]
/// at a time in lockstep; each answer is bit for bit what [`solve`] gives for it alone.
pub fn solve_many(
    progs: &[&DenseProgram],
    ws: &mut DenseWorkspace,
    settings: &SolverSettings,
    outs: &mut [DenseSolution],
) {
    assert_eq!(progs.len(), outs.len(), "one solution per program");
    let order = &mut ws.order;
    order.clear();
    order.extend(0..progs.len());
    // same shape next to each other, in input order within a shape
    order.sort_by(|&a, &b| {
        let (pa, pb) = (progs[a], progs[b]);
        (pa.n, pa.m(), &pa.blocks)
            .cmp(&(pb.n, pb.m(), &pb.blocks))
            .then(a.cmp(&b))
    });
    let mut start = 0;
    while start < ws.order.len() {
        let first = progs[ws.order[start]];
        let mut end = start + 1;
        while end < ws.order.len() && end - start < LANES && same_shape(progs[ws.order[end]], first)
        {
            end += 1;
        }
        let chunk = &ws.order[start..end];
        // a full batch; what is left of a shape in a batch padded with copies of its last
        // program (lanes are independent, so the copies change nothing), or alone
        match chunk.len() {
            1 => {
                let i = chunk[0];
                ws.one.load(&[progs[i]]);
                let out = std::slice::from_mut(&mut outs[i]);
                let p = &mut Progress::default();
                run_fastest(&first.blocks, first.n, &mut ws.one, settings, out, p, None, 0);
            }
            2..=FEW => {
                batch(&mut ws.few, progs, chunk, settings, outs, &mut ws.lanes_few, None);
            }
            _ => {
                let narrower = Some((&mut ws.few, &mut ws.lanes_few));
                let many = &mut ws.lanes_many;
                ws.narrowed += batch(&mut ws.many, progs, chunk, settings, outs, many, narrower) as u64;
            }
        }
        start = end;
    }
}

/// Programs `chunk` (indices into `progs`, at most L, of one shape) in one lockstep batch, the
/// lanes beyond them padded with the last one; answers into `outs`. With a `narrower` batch
/// (its work and its lanes' answers), the last [`FEW`] or fewer programs still running move
/// there, and the answer is whether they did: a lane costs what its batch's width does, and
/// the slowest programs of a batch often run several iterations after the others have ended
/// (a fifth of the 8-lane work on the default sweep went to lanes that had finished).
fn batch<const L: usize>(
    work: &mut Work<L>,
    progs: &[&DenseProgram],
    chunk: &[usize],
    settings: &SolverSettings,
    outs: &mut [DenseSolution],
    lanes: &mut [DenseSolution; L],
    narrower: Option<(&mut Work<FEW>, &mut [DenseSolution; FEW])>,
) -> bool {
    let group: [&DenseProgram; L] = std::array::from_fn(|k| progs[chunk[k.min(chunk.len() - 1)]]);
    // the callers' buffers are lent to the lanes and handed back filled
    for (k, &i) in chunk.iter().enumerate() {
        std::mem::swap(&mut lanes[k], &mut outs[i]);
    }
    work.load(&group);
    let (blocks, n) = (&group[0].blocks, group[0].n);
    // the padding lanes answer nothing: ended from the start, so that they neither run nor
    // count as running (a batch of five hands its last four on like a batch of eight)
    let mut p = Progress::default();
    for k in chunk.len()..L {
        p.done[k] = true;
    }
    let hand_off = if narrower.is_some() { FEW } else { 0 };
    let next = run_fastest(blocks, n, work, settings, lanes, &mut p, None, hand_off);
    let narrowed = next.is_some();
    if let (Some(next), Some((few, few_lanes))) = (next, narrower) {
        // at most FEW lanes still run (the hand-off's condition), at least one (else no hand-off)
        let mut running = [0; FEW];
        let mut k = 0;
        for l in (0..L).filter(|&l| !p.done[l]) {
            running[k] = l;
            k += 1;
        }
        let running = &running[..k];
        few.take_lanes(work, running);
        let mut q = Progress::<FEW>::take_lanes(&p, running);
        for (j, &l) in running.iter().enumerate() {
            std::mem::swap(&mut lanes[l], &mut few_lanes[j]);
        }
        run_fastest(blocks, n, few, settings, few_lanes, &mut q, Some(next), 0);
        for (j, &l) in running.iter().enumerate() {
            std::mem::swap(&mut lanes[l], &mut few_lanes[j]);
        }
    }
    for (k, &i) in chunk.iter().enumerate() {
        std::mem::swap(&mut lanes[k], &mut outs[i]);
    }
    narrowed
}

fn same_shape(a: &DenseProgram, b: &DenseProgram) -> bool {
    a.n == b.n && a.blocks == b.blocks
}

/// [`run`], compiled for AVX2 where the processor has it (the same IEEE operations, so the
/// same bits, on any processor: Rust never fuses a multiply and an add on its own).
#[allow(clippy::too_many_arguments)]
fn run_fastest<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &SolverSettings,
    outs: &mut [DenseSolution],
    p: &mut Progress<L>,
    resume: Option<u32>,
    hand_off: usize,
) -> Option<u32> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above
        return unsafe { run_avx2(blocks, n, ws, st, outs, p, resume, hand_off) };
    }
    run(blocks, n, ws, st, outs, p, resume, hand_off)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn run_avx2<const L: usize>(
    blocks: &[Block],
    n: usize,
    ws: &mut Work<L>,
    st: &SolverSettings,
    outs: &mut [DenseSolution],
    p: &mut Progress<L>,
    resume: Option<u32>,
    hand_off: usize,
) -> Option<u32> {
    run(blocks, n, ws, st, outs, p, resume, hand_off)
}
