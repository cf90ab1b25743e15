//! A small dense interior-point solver for the sweep's many tiny conic programs: linear
//! objective, non-negative and second-order cones only (every problem of SPEC §5–§6 except the
//! log-det barriers), at most a few dozen rows and variables.
//!
//! Problem (the same standard form as clarabel's): minimize cᵀx subject to Gx + s = h,
//! s ∈ K = R₊^l × Q^{q₁} × ⋯ (Q^q = {(s₀, s₁) : ‖s₁‖ ≤ s₀}). Dual: maximize −hᵀz subject to
//! Gᵀz + c = 0, z ∈ K.
//!
//! Method: the homogeneous self-dual embedding (Gᵀz + cτ = 0, s = hτ − Gx, κ = −cᵀx − hᵀz,
//! (s, z, τ, κ) ⪰ 0), so infeasible and unbounded problems end with a certificate instead of
//! diverging; Nesterov–Todd scaling recomputed from (s, z) every iteration; Mehrotra
//! predictor–corrector steps; each Newton system reduced to the normal equations
//! Gᵀ W⁻² G (n × n), formed from W⁻¹G and factored as Rᵀ R by Cholesky, with one step of
//! iterative refinement for the direction taken and the starting point (none for the
//! predictor, which only sets the centring, nor for the embedding's (−c, h) solve).
//!
//! Lockstep: [`solve_many`] runs programs of the same shape (variables and cone blocks) [`LANES`]
//! at a time, one per SIMD lane. Every operation is lane by lane and one generic code serves
//! every lane count, so a program's iterates, status and iteration count are exactly, bit for
//! bit, those of solving it alone with [`solve`]; a lane that has finished keeps its answer and
//! stops moving while the others go on. Once few of a batch of eight still run after an
//! iteration's verdicts, they move to the shape's tail, a batch of eight gathering the running
//! lanes of several batches, each lane at its own iteration, which runs whenever it holds
//! enough of them; its last lanes finish in a batch of four, which costs half as much per
//! iteration. A shape's last few programs fill a batch padded with copies of the last one
//! (lanes being independent, the copies change nothing). The lockstep
//! code is compiled a second time for AVX2 and chosen at run time. The workspace's buffers are
//! owned by the caller and reused from problem to problem: a solve allocates nothing once they
//! have grown. Checked against clarabel on every problem type in `tests/dense_solver.rs`.

mod batch;
mod cones;
mod ipm;
mod kkt;
mod lanes;
mod program;
mod work;

pub use batch::{solve, solve_many, DenseWorkspace, LANES};
pub use program::{Block, DenseProgram, DenseSolution};
