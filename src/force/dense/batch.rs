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
    /// A group's last two to four programs, and a shape's last running lanes.
    few: Work<FEW>,
    many: Work<LANES>,
    /// The running lanes batches of [`LANES`] handed on, gathered from several batches.
    tail: Work<LANES>,
    /// Programs of [`solve_many`] by shape, reused.
    order: Vec<usize>,
    /// Batches of [`LANES`] whose last running programs went on in the tail.
    narrowed: u64,
    /// Hand-offs whose lanes joined running lanes of an earlier batch in the tail.
    merged: u64,
}

impl DenseWorkspace {
    /// How many batches of [`LANES`] programs handed their last [`FEW`] or fewer still running
    /// on (see [`solve_many`]), since the workspace was made.
    pub fn narrowed(&self) -> u64 {
        self.narrowed
    }

    /// How many times lanes handed on by different batches ran side by side.
    pub fn merged(&self) -> u64 {
        self.merged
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
    run_fastest(&p.blocks, p.n, &mut ws.one, settings, one, &[0], &mut Progress::default(), true, 0);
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
    let mut order = std::mem::take(&mut ws.order);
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
    while start < order.len() {
        let first = progs[order[start]];
        let mut end = start + 1;
        while end < order.len() && same_shape(progs[order[end]], first) {
            end += 1;
        }
        solve_shape(ws, progs, &order[start..end], settings, outs);
        start = end;
    }
    ws.order = order;
}

/// The programs `group` (indices into `progs`, all of one shape): batches of [`LANES`], each
/// handing its last [`FEW`] or fewer running programs to the tail, where lanes of several
/// batches go on side by side, each at its own iteration; what is left of the group in a
/// batch padded with copies of its last program (lanes are independent, so the copies change
/// nothing), or alone. A lane costs what its batch's width does, and the slowest programs of a
/// batch often run several iterations after the others have ended (a fifth of the 8-lane
/// work on the default sweep went to lanes that had finished; in 4-lane batches finishing
/// them alone, under half the lanes ran).
fn solve_shape(
    ws: &mut DenseWorkspace,
    progs: &[&DenseProgram],
    group: &[usize],
    settings: &SolverSettings,
    outs: &mut [DenseSolution],
) {
    let first = progs[group[0]];
    let (blocks, n) = (&first.blocks, first.n);
    let mut tail = Tail { p: Progress::empty(), owner: [0; LANES], sized: false };
    for chunk in group.chunks(LANES) {
        match chunk.len() {
            1 => {
                ws.one.load(&[progs[chunk[0]]]);
                let p = &mut Progress::default();
                run_fastest(blocks, n, &mut ws.one, settings, outs, &[chunk[0]], p, true, 0);
            }
            2..=FEW => {
                let (mut p, owner) = load(&mut ws.few, progs, chunk);
                run_fastest(blocks, n, &mut ws.few, settings, outs, &owner, &mut p, true, 0);
            }
            _ => {
                let (mut p, owner) = load(&mut ws.many, progs, chunk);
                if run_fastest(blocks, n, &mut ws.many, settings, outs, &owner, &mut p, true, FEW) {
                    ws.narrowed += 1;
                    ws.merged += (tail.p.running() > 0) as u64;
                    tail.take(&mut ws.tail, &ws.many, &p, &owner);
                    if tail.p.running() > FEW {
                        run_fastest(blocks, n, &mut ws.tail, settings, outs, &tail.owner, &mut tail.p, false, FEW);
                    }
                }
            }
        }
    }
    // the tail's last lanes (at most FEW: it ran whenever it held more) in a narrower batch
    let running: Vec<usize> = (0..LANES).filter(|&l| !tail.p.done[l]).collect();
    if !running.is_empty() {
        ws.few.take_lanes(&ws.tail, &running);
        let mut q = Progress::<FEW>::take_lanes(&tail.p, &running);
        let owner: [usize; FEW] = std::array::from_fn(|j| tail.owner[running[j.min(running.len() - 1)]]);
        run_fastest(blocks, n, &mut ws.few, settings, outs, &owner, &mut q, false, 0);
    }
}

/// Programs `chunk` (at most L, of one shape) into the lanes of `work`, the lanes beyond them
/// padded with the last one and ended from the start (they neither run nor count as running);
/// their progress and the program each lane answers for.
fn load<const L: usize>(
    work: &mut Work<L>,
    progs: &[&DenseProgram],
    chunk: &[usize],
) -> (Progress<L>, [usize; L]) {
    let owner: [usize; L] = std::array::from_fn(|k| chunk[k.min(chunk.len() - 1)]);
    let group: [&DenseProgram; L] = std::array::from_fn(|k| progs[owner[k]]);
    work.load(&group);
    let mut p = Progress::default();
    for k in chunk.len()..L {
        p.done[k] = true;
    }
    (p, owner)
}

/// The running lanes batches of [`LANES`] handed on: their progress and the program each
/// lane answers for.
struct Tail {
    p: Progress<LANES>,
    owner: [usize; LANES],
    /// Whether the tail's work is sized for this shape yet.
    sized: bool,
}

impl Tail {
    /// The running lanes of `from` (at most [`FEW`]) join the lanes of `work` that hold none.
    fn take(&mut self, work: &mut Work<LANES>, from: &Work<LANES>, p: &Progress<LANES>, owner: &[usize; LANES]) {
        let running = (0..LANES).filter(|&l| !p.done[l]);
        if !self.sized {
            // every lane a copy of one real lane, so that the empty ones compute on numbers
            // like the others (they are ended: they answer nothing)
            let (n, m) = (from.data.c.len(), from.data.h.len());
            work.size_for(n, m);
            let l = running.clone().next().unwrap_or(0);
            for k in 0..LANES {
                work.copy_lane(k, from, l);
            }
            self.sized = true;
        }
        // at most FEW lanes join, into the at least LANES − FEW the tail has free (it runs
        // whenever it holds more than FEW)
        let free: Vec<usize> = (0..LANES).filter(|&k| self.p.done[k]).collect();
        debug_assert!(running.clone().count() <= free.len());
        for (k, l) in free.into_iter().zip(running) {
            work.copy_lane(k, from, l);
            self.p.copy_lane(k, p, l);
            self.owner[k] = owner[l];
        }
    }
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
    owner: &[usize; L],
    p: &mut Progress<L>,
    fresh: bool,
    hand_off: usize,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above
        return unsafe { run_avx2(blocks, n, ws, st, outs, owner, p, fresh, hand_off) };
    }
    run(blocks, n, ws, st, outs, owner, p, fresh, hand_off)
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
    owner: &[usize; L],
    p: &mut Progress<L>,
    fresh: bool,
    hand_off: usize,
) -> bool {
    run(blocks, n, ws, st, outs, owner, p, fresh, hand_off)
}
