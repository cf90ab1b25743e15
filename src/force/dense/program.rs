//! The dense solver's problem data (min cᵀx s.t. Gx + s = h, s in the cone blocks) and its
//! answer (its stopping rules are the shared [`SolverSettings`](super::super::settings::SolverSettings)).

use super::super::status::Status;

/// One cone block of the rows, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Block {
    /// `dim` rows, each ≥ 0.
    Nonneg(usize),
    /// `dim` rows (s₀, s₁…): ‖s₁‖ ≤ s₀.
    Soc(usize),
}

impl Block {
    pub(super) fn dim(self) -> usize {
        match self {
            Block::Nonneg(d) | Block::Soc(d) => d,
        }
    }
    /// Degree of the block (its barrier parameter): d for R₊^d, 1 for a second-order cone.
    pub(super) fn degree(self) -> usize {
        match self {
            Block::Nonneg(d) => d,
            Block::Soc(_) => 1,
        }
    }
}

/// min cᵀx s.t. G x + s = h, s in the cone blocks (dense, G row-major m × n).
#[derive(Debug, Clone, Default)]
pub struct DenseProgram {
    pub n: usize,
    pub c: Vec<f64>,
    /// G, m × n, row-major.
    pub g: Vec<f64>,
    pub h: Vec<f64>,
    pub blocks: Vec<Block>,
}

impl DenseProgram {
    pub fn m(&self) -> usize {
        self.h.len()
    }
    /// Empties the program for `n` variables, keeping its buffers.
    pub fn reset(&mut self, n: usize) {
        self.n = n;
        self.c.clear();
        self.c.resize(n, 0.0);
        self.g.clear();
        self.h.clear();
        self.blocks.clear();
    }
    /// Appends the row s = aᵀx + b (so G's row is −a and h = b).
    pub fn push_row(&mut self, a: &[f64], b: f64) {
        debug_assert_eq!(a.len(), self.n);
        self.g.extend(a.iter().map(|v| -v));
        self.h.push(b);
    }
    /// Declares that the last `dim` rows pushed form a block of this kind.
    pub fn close_block(&mut self, block: Block) {
        let rows: usize = self.blocks.iter().map(|b| b.dim()).sum::<usize>() + block.dim();
        debug_assert_eq!(rows, self.m());
        // merge consecutive non-negative blocks
        if let (Block::Nonneg(d), Some(Block::Nonneg(last))) = (block, self.blocks.last_mut()) {
            *last += d;
            return;
        }
        self.blocks.push(block);
    }
}

/// Result of [`solve`]: the primal x and dual z (one per row) when solved; for an infeasible
/// problem z is the certificate (Gᵀz = 0, hᵀz = −1), for an unbounded one x is (cᵀx = −1).
#[derive(Debug, Clone, Default)]
pub struct DenseSolution {
    pub status: Option<Status>,
    pub x: Vec<f64>,
    pub s: Vec<f64>,
    pub z: Vec<f64>,
    pub iterations: u32,
}
