//! handsyn's dense interior-point solver against clarabel on every problem type it takes
//! (force closure, Ψ_f, Ψ_τ, Ψ_η on the sweep's own grasps; feasibility, normal-sum, norm and
//! max-margin over every contact model; plain LPs and SOCPs, infeasible and unbounded ones),
//! and its solutions against the optimality (KKT) conditions directly.

mod common;

use nalgebra::DMatrix as Mat;
use handsyn::dataset::{ingest, Dataset};
use handsyn::force::dense::{
    self, Block, DenseProgram, DenseSolution, DenseWorkspace,
};
use handsyn::force::{
    force_closure, ContactCone, ForceProblem, Objective, Solver, SolverSettings, Status,
};
use handsyn::grasp::{optimal_grasp_force, ContactModel, Cost};
use handsyn::stages;

use handsyn::synth::SplitMix64 as Rng;

/// Optimal values agree to 1e-8 relative (1e-10 absolute near zero): both backends stop by the
/// same rules (gap 1e-10 relative, residuals 1e-10), and an objective can move by a few times
/// the gap through the residuals; the largest difference seen is 1.3e-9 (credit_card, Ψ_η).
fn agree(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-10 + 1e-8 * x.abs().max(y.abs()),
        (None, None) => true,
        _ => false,
    }
}

fn same_outcome(a: Status, b: Status) -> bool {
    a.solved() == b.solved() && (a.solved() || a == b)
}

#[test]
fn sweep_problems_agree_with_clarabel() {
    let ds = Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let pca = handsyn::synergy::pca(&ing.pca_postures(), 15).unwrap();
    let s = Mat::from_fn(15, 15, |i, k| pca.synergies[k][i]);
    let grasps =
        stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    let mut rng = Rng(7);
    let (mut checked, mut infeasible, mut by_dense) = (0, 0, 0);
    // every 3rd object (precision and power grasps, 3 to 11 contacts), 15 random subsets each
    for g in grasps.iter().step_by(3) {
        let cones = stages::sweep_work::cones_of(g);
        for _ in 0..15 {
            let mask = 1 + (rng.uniform() * 32_766.0) as u32;
            let cols: Vec<usize> = (0..15).filter(|k| mask & (1 << k) != 0).collect();
            let sm = Mat::from_fn(15, cols.len(), |i, j| s[(i, cols[j])]);
            let sub = g.matrices.synergy_subspace(&sm);
            if sub.e_s() == 0 {
                continue;
            }
            let what = format!("{} mask {mask}", g.object);
            let a = force_closure(&cones, &sub.e_s, g.matrices.rank_g, &SolverSettings::dense());
            let b = force_closure(&cones, &sub.e_s, g.matrices.rank_g, &SolverSettings::clarabel());
            assert!(
                same_outcome(a.status, b.status),
                "{what} FC: {:?} vs {:?}",
                a.status,
                b.status
            );
            assert_eq!(a.force_closure, b.force_closure, "{what}");
            assert_eq!(b.backend, Solver::Clarabel);
            by_dense += (a.backend == Solver::Dense) as usize;
            assert!(
                agree(a.margin, b.margin),
                "{what} FC margin {:?} vs {:?}",
                a.margin,
                b.margin
            );
            checked += 1;
            for cost in Cost::ALL {
                let a = optimal_grasp_force(&g.matrices, &sub, &cones, cost, 0.1, &SolverSettings::dense());
                let b = optimal_grasp_force(&g.matrices, &sub, &cones, cost, 0.1, &SolverSettings::clarabel());
                assert!(
                    same_outcome(a.status, b.status),
                    "{what} {}: {:?} vs {:?}",
                    cost.as_str(),
                    a.status,
                    b.status
                );
                assert!(
                    agree(a.value, b.value),
                    "{what} {}: {:?} vs {:?}",
                    cost.as_str(),
                    a.value,
                    b.value
                );
                infeasible += (a.status == Status::Infeasible) as usize;
                by_dense += (a.backend == Solver::Dense) as usize;
                checked += 1;
            }
        }
    }
    assert!(
        checked > 400 && infeasible > 20,
        "{checked} problems, {infeasible} infeasible"
    );
    // the comparison is of the two solvers, not of clarabel with itself: the dense solver
    // answered (nearly) every problem on its own
    assert!(
        by_dense * 100 >= checked * 95,
        "the dense solver answered only {by_dense} of {checked}"
    );
}

/// Random admissible-force problems over every contact model, every objective the dense
/// solver takes; f₀ strictly inside every cone so each is feasible (max-margin bounded by box
/// bounds), plus f_min large enough to make some infeasible.
#[test]
fn every_objective_and_contact_model_agrees_with_clarabel() {
    let mut rng = Rng(11);
    let models = [
        ContactModel::Fpc,
        ContactModel::Pcwf,
        ContactModel::Sfce,
        ContactModel::Sfcl,
    ];
    let mut seen = std::collections::HashSet::new();
    for trial in 0..160 {
        let k = 2 + trial % 4;
        let cones: Vec<ContactCone> = (0..k)
            .map(|i| ContactCone {
                model: models[(trial / 4 + i) % 4],
                mu: 0.3 + rng.uniform(),
                mu_torsion: 2.0 + 5.0 * rng.uniform(),
            })
            .collect();
        let c: usize = cones.iter().map(|k| k.dims()).sum();
        let m = 1 + trial % 5;
        let basis = Mat::from_fn(c, m, |_, _| rng.normal());
        let mut f0 = vec![0.0; c];
        let mut o = 0;
        for cone in &cones {
            f0[o + cone.model.normal_index()] = 1.0 + rng.uniform();
            o += cone.dims();
        }
        let f_min = if trial % 3 == 0 {
            Some(0.5 + 3.0 * rng.uniform())
        } else {
            None
        };
        let bounds = (trial % 2 == 0).then_some([-5.0, 5.0]);
        let problem = ForceProblem {
            cones: cones.clone(),
            f0,
            basis,
            f_min,
            bounds,
            joints: None,
        };
        let weights: Vec<f64> = (0..k).map(|_| 0.5 + rng.uniform()).collect();
        let mut objectives = vec![
            Objective::Feasibility,
            Objective::NormalSum(weights),
            Objective::Norm(Mat::from_fn(c + 1, c, |_, _| rng.normal())),
        ];
        if bounds.is_some() {
            objectives.push(Objective::MaxMargin);
        }
        for objective in &objectives {
            let a = problem.solve_with(objective, &SolverSettings::dense());
            let b = problem.solve_with(objective, &SolverSettings::clarabel());
            let what = format!("trial {trial} {objective:?}");
            assert!(
                same_outcome(a.status, b.status),
                "{what}: {:?} vs {:?}",
                a.status,
                b.status
            );
            assert!(
                agree(a.objective, b.objective),
                "{what}: {:?} vs {:?}",
                a.objective,
                b.objective
            );
            seen.insert((std::mem::discriminant(objective), a.status.solved()));
        }
    }
    // every objective solved somewhere, and some problems infeasible
    assert!(seen.len() >= 5, "{seen:?}");
}

fn random_program(rng: &mut Rng, n: usize, blocks: &[Block]) -> DenseProgram {
    let mut p = DenseProgram::default();
    p.reset(n);
    // h inside the cone (x = 0 strictly feasible) and c = −Gᵀz₀ with z₀ inside the cone
    // (dual strictly feasible): an optimum exists
    let mut z0 = Vec::new();
    for &b in blocks {
        let d = match b {
            Block::Nonneg(d) | Block::Soc(d) => d,
        };
        // a point strictly inside the block (row r of it)
        let inside = |r: usize, rng: &mut Rng| match b {
            Block::Nonneg(_) => 0.5 + rng.uniform(),
            Block::Soc(_) if r == 0 => d as f64,
            Block::Soc(_) => rng.normal() * 0.5,
        };
        for r in 0..d {
            let a: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            let h = inside(r, rng);
            p.push_row(&a, h);
            z0.push(inside(r, rng));
        }
        p.close_block(b);
    }
    let m = p.m();
    for j in 0..n {
        p.c[j] = -(0..m).map(|i| p.g[i * n + j] * z0[i]).sum::<f64>();
    }
    p
}

fn in_cone(blocks: &[Block], u: &[f64], tol: f64) -> bool {
    let mut o = 0;
    blocks.iter().all(|&b| match b {
        Block::Nonneg(d) => {
            o += d;
            u[o - d..o].iter().all(|&v| v >= -tol)
        }
        Block::Soc(d) => {
            o += d;
            let t = &u[o - d..o];
            t[0] >= t[1..].iter().map(|v| v * v).sum::<f64>().sqrt() - tol
        }
    })
}

/// The optimality conditions, checked directly on the dense solver's answer: Gx + s = h,
/// Gᵀz + c = 0, s and z in the cone, sᵀz = 0 (so cᵀx = −hᵀz).
#[test]
fn dense_solutions_satisfy_the_kkt_conditions() {
    let mut rng = Rng(3);
    let (mut ws, mut sol) = (DenseWorkspace::default(), DenseSolution::default());
    for trial in 0..200 {
        let n = 1 + trial % 7;
        let blocks: Vec<Block> = match trial % 3 {
            0 => vec![Block::Nonneg(2 * n + 1)],
            1 => vec![Block::Soc(3), Block::Nonneg(n), Block::Soc(n + 2)],
            _ => (0..1 + n / 2)
                .map(|i| Block::Soc(2 + i % 3))
                .chain([Block::Nonneg(2)])
                .collect(),
        };
        let p = random_program(&mut rng, n, &blocks);
        dense::solve(&p, &mut ws, &SolverSettings::default(), &mut sol);
        assert_eq!(sol.status, Some(Status::Optimal), "trial {trial}");
        let m = p.m();
        let scale = 1.0 + p.h.iter().chain(&p.c).fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..m {
            let r = (0..n).map(|j| p.g[i * n + j] * sol.x[j]).sum::<f64>() + sol.s[i] - p.h[i];
            assert!(
                r.abs() <= 1e-7 * scale,
                "trial {trial}: primal residual {r:e}"
            );
        }
        for j in 0..n {
            let r = (0..m).map(|i| p.g[i * n + j] * sol.z[i]).sum::<f64>() + p.c[j];
            assert!(
                r.abs() <= 1e-7 * scale,
                "trial {trial}: dual residual {r:e}"
            );
        }
        assert!(
            in_cone(&p.blocks, &sol.s, 1e-9) && in_cone(&p.blocks, &sol.z, 1e-9),
            "trial {trial}"
        );
        let gap: f64 = sol.s.iter().zip(&sol.z).map(|(a, b)| a * b).sum();
        assert!(gap.abs() <= 1e-7 * scale, "trial {trial}: sᵀz = {gap:e}");
    }
}

/// Infeasible and unbounded programs end with valid certificates, not errors.
#[test]
fn infeasible_and_unbounded_programs_give_certificates() {
    let (mut ws, mut sol) = (DenseWorkspace::default(), DenseSolution::default());
    // x ≥ 1 and x ≤ 0: rows s = x − 1 ≥ 0, s = −x ≥ 0
    let mut p = DenseProgram::default();
    p.reset(1);
    p.push_row(&[1.0], -1.0);
    p.push_row(&[-1.0], 0.0);
    p.close_block(Block::Nonneg(2));
    dense::solve(&p, &mut ws, &SolverSettings::default(), &mut sol);
    assert_eq!(sol.status, Some(Status::Infeasible));
    // certificate: z ≥ 0, Gᵀz = 0, hᵀz = −1
    let gz: f64 = (0..2).map(|i| p.g[i] * sol.z[i]).sum();
    let hz: f64 = (0..2).map(|i| p.h[i] * sol.z[i]).sum();
    assert!(
        sol.z.iter().all(|&v| v >= 0.0) && gz.abs() < 1e-8 && (hz + 1.0).abs() < 1e-9,
        "{:?}",
        sol.z
    );

    // ‖(x₁, x₂)‖ ≤ 1 + x₁ and minimize −x₂ − x₁... unbounded along x₁ → ∞ with x₂ ≈ √(2x₁)
    let mut p = DenseProgram::default();
    p.reset(2);
    p.push_row(&[1.0, 0.0], 1.0);
    p.push_row(&[1.0, 0.0], 0.0);
    p.push_row(&[0.0, 1.0], 0.0);
    p.close_block(Block::Soc(3));
    p.c = vec![-1.0, 0.0];
    dense::solve(&p, &mut ws, &SolverSettings::default(), &mut sol);
    assert_eq!(sol.status, Some(Status::Unbounded));
    // certificate: cᵀx = −1 and −Gx in the cone (a recession direction)
    let cx = -sol.x[0];
    let dir = [sol.x[0], sol.x[0], sol.x[1]];
    assert!(
        (cx + 1.0).abs() < 1e-9 && dir[0] >= (dir[1] * dir[1] + dir[2] * dir[2]).sqrt() - 1e-8,
        "{:?}",
        sol.x
    );
}

/// Lockstep solves change nothing: programs of mixed shapes (some infeasible, some unbounded,
/// one with a NaN, so lanes finish at different iterations and with different statuses) solved
/// together give, bit for bit, each program's own solve: status, iterations, x, s, z, whether
/// a program lands in a full batch (and finishes there, or in the tail beside the last
/// programs of other batches, each at its own iteration, or in the narrower batch the tail's
/// last lanes move to), a padded one or alone.
#[test]
fn lockstep_solves_equal_solving_each_program_alone() {
    let mut rng = Rng(11);
    let shapes: [(usize, Vec<Block>); 4] = [
        (
            3,
            vec![
                Block::Soc(3),
                Block::Soc(3),
                Block::Nonneg(3),
                Block::Soc(4),
            ],
        ),
        (2, vec![Block::Nonneg(7)]),
        (4, vec![Block::Soc(3), Block::Nonneg(2), Block::Soc(5)]),
        (3, vec![Block::Soc(4), Block::Nonneg(4)]),
    ];
    // 9, 43, 2 and 1 programs of the four shapes, interleaved: full batches (five of the second
    // shape, whose last programs meet in the tail), a batch padded with copies, a small padded
    // batch and a program alone
    let counts = [9, 43, 2, 1];
    let mut kinds: Vec<usize> = Vec::new();
    for round in 0..43 {
        for (shape, &count) in counts.iter().enumerate() {
            if round < count {
                kinds.push(shape);
            }
        }
    }
    let mut progs = Vec::new();
    for (k, &shape) in kinds.iter().enumerate() {
        let (n, blocks) = &shapes[shape];
        let mut p = random_program(&mut rng, *n, blocks);
        match k {
            // h far outside the cone: infeasible, or at least a long way from the others
            4 | 9 => p.h.iter_mut().for_each(|v| *v = -10.0 - v.abs()),
            // no objective's lower bound: c pushed along a recession direction
            7 => p.c.iter_mut().for_each(|v| *v = -*v * 50.0),
            13 => p.g[2] = f64::NAN,
            _ => {}
        }
        progs.push(p);
    }
    let settings = SolverSettings::default();
    let mut ws = DenseWorkspace::default();
    let alone: Vec<DenseSolution> = progs
        .iter()
        .map(|p| {
            let mut sol = DenseSolution::default();
            dense::solve(p, &mut ws, &settings, &mut sol);
            sol
        })
        .collect();
    let refs: Vec<&DenseProgram> = progs.iter().collect();
    let mut together = vec![DenseSolution::default(); progs.len()];
    dense::solve_many(&refs, &mut ws, &settings, &mut together);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut statuses = std::collections::BTreeSet::new();
    let mut iterations = std::collections::BTreeSet::new();
    for (k, (a, b)) in alone.iter().zip(&together).enumerate() {
        assert_eq!(a.status, b.status, "program {k}");
        assert_eq!(a.iterations, b.iterations, "program {k}");
        assert_eq!(bits(&a.x), bits(&b.x), "program {k}: x");
        assert_eq!(bits(&a.s), bits(&b.s), "program {k}: s");
        assert_eq!(bits(&a.z), bits(&b.z), "program {k}: z");
        statuses.insert(format!("{:?}", a.status));
        iterations.insert(a.iterations);
    }
    // the batch really mixed outcomes and lengths, and full batches finished their slowest
    // programs in a narrower one
    assert!(statuses.len() >= 3, "{statuses:?}");
    assert!(iterations.len() >= 4, "{iterations:?}");
    assert!(ws.narrowed() > 0, "no batch handed its last programs on");
    assert!(ws.merged() > 0, "the last programs of different batches never ran side by side");
}
