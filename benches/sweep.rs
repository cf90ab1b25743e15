//! Sweep benchmark: the default dataset's grasps at nominal stiffness. First a sample of the
//! 32,767 synergy subsets per object, force closure + Ψ_f + Ψ_τ + Ψ_η for each, solved one by
//! one (no shortcuts) with each solver to measure the time per problem; the sampled problems
//! with their optimal values go to `target/sweep-sample.json` for `benches/cvxpy_compare.py`.
//! Then the full default sweep as the sweep stage runs it: every subset of every object.
//!
//! Run: `cargo bench --bench sweep` (then `python3 benches/cvxpy_compare.py`);
//! `-- --sweep-only` for the full sweep alone, `-- --per-object` for a line per object,
//! `-- --object NAME` (repeatable) for those objects only.

use std::time::Instant;
// the allocator of the handsyn binary, so the figures are the tool's
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use handsyn::dataset::{ingest, Dataset};
use handsyn::force::{force_closure, ContactCone, Solver, SolverSettings};
use handsyn::grasp::{optimal_grasp_force, Cost};
use handsyn::stages;
use handsyn::sweep::{self, SubsetFamily, SweepSettings};
use serde_json::json;

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let ds = Dataset::load(&root.join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let pca = handsyn::synergy::pca(&ing.pca_postures(), 15).unwrap();
    let s = nalgebra::DMatrix::from_fn(15, 15, |i, k| pca.synergies[k][i]);
    let grasps =
        stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    let all = sweep::subsets(15, &[SubsetFamily::All]).expect("15 synergies");
    // every 331st subset: ~99 per object, all sizes
    let sample: Vec<handsyn::sweep::Mask> = all.iter().copied().step_by(331).collect();

    // one problem at a time, timed, no shortcuts, with each solver (skipped with --sweep-only)
    let sweep_only = std::env::args().any(|a| a == "--sweep-only");
    let mut problems = Vec::new();
    let mut solve_time = [0.0f64; 2];
    let (mut worst_rel, mut worst_abs) = (0.0f64, 0.0f64);
    let timed = |f: &mut dyn FnMut() -> (Option<f64>, handsyn::force::Status)| {
        let t = Instant::now();
        let r = f();
        (r, t.elapsed().as_secs_f64())
    };
    for g in grasps.iter().filter(|_| !sweep_only) {
        let cones: Vec<ContactCone> = stages::sweep_work::cones_of(g);
        for &mask in &sample {
            let cols: Vec<usize> = (0..15).filter(|k| mask & (1 << k) != 0).collect();
            let sm = nalgebra::DMatrix::from_fn(15, cols.len(), |i, j| s[(i, cols[j])]);
            let sub = g.matrices.synergy_subspace(&sm);
            if sub.e_s() == 0 {
                continue;
            }
            let basis: Vec<Vec<f64>> = (0..sub.e_s.nrows())
                .map(|i| (0..sub.e_s.ncols()).map(|k| sub.e_s[(i, k)]).collect())
                .collect();
            let cone_json: Vec<_> = cones
                .iter()
                .map(|c| json!({"model": c.model.as_str(), "mu": c.mu, "mu_torsion": c.mu_torsion}))
                .collect();
            for kind in ["fc", "psi_f", "psi_tau", "psi_eta"] {
                let cost = Cost::ALL.into_iter().find(|c| c.as_str() == kind);
                let run = |solver: Solver| {
                    timed(&mut || match cost {
                        None => {
                            let fc = force_closure(&cones, &sub.e_s, g.matrices.rank_g, &SolverSettings::with_backend(solver));
                            (fc.margin, fc.status)
                        }
                        Some(c) => {
                            let o = optimal_grasp_force(&g.matrices, &sub, &cones, c, 0.1, &SolverSettings::with_backend(solver));
                            (o.value, o.status)
                        }
                    })
                };
                let ((ref_value, _), t_ref) = run(Solver::Clarabel);
                let ((value, status), t_dense) = run(Solver::Dense);
                solve_time[0] += t_ref;
                solve_time[1] += t_dense;
                if let (Some(a), Some(b)) = (value, ref_value) {
                    // relative where the value is not tiny; absolute (solver tolerance) near zero
                    if a.abs().max(b.abs()) > 1e-3 {
                        worst_rel = worst_rel.max((a - b).abs() / a.abs().max(b.abs()));
                    } else {
                        worst_abs = worst_abs.max((a - b).abs());
                    }
                }
                let mut p = json!({"kind": kind, "object": g.object, "mask": mask, "cones": cone_json, "basis": basis, "value": value, "status": handsyn::stages::columns::status::name(status), "clarabel_value": ref_value, "rust_seconds": t_dense});
                if let Some(c) = cost {
                    let w = match c {
                        Cost::Force => nalgebra::DMatrix::<f64>::identity(g.matrices.c(), g.matrices.c()),
                        Cost::Torque => g.matrices.j.transpose().to_owned(),
                        Cost::SynergyTorque => sm.transpose() * g.matrices.j.transpose(),
                    };
                    let weight: Vec<Vec<f64>> = (0..w.nrows())
                        .map(|i| (0..w.ncols()).map(|k| w[(i, k)]).collect())
                        .collect();
                    p["weight"] = json!(weight);
                    p["f_min"] = json!(0.1);
                }
                problems.push(p);
            }
        }
    }
    // nothing was solved one by one with --sweep-only: no figures to print (they would be NaN)
    if !sweep_only {
        let n = problems.len() as f64;
        println!("{} problems solved one by one (FC, Ψ_f, Ψ_τ, Ψ_η of sampled subsets), through handsyn's builder:", problems.len());
        println!(
            "  clarabel {:.3} ms per problem; dense {:.3} ms per problem ({:.1}× faster)",
            1e3 * solve_time[0] / n,
            1e3 * solve_time[1] / n,
            solve_time[0] / solve_time[1]
        );
        println!("  dense vs clarabel: largest relative difference {worst_rel:.2e} (values > 1e-3), largest absolute difference {worst_abs:.2e} (values ≤ 1e-3)");
        println!(
            "full sweep without shortcuts, extrapolated: 57 × 32,767 × 4 problems ≈ {:.0} s (clarabel), {:.0} s (dense) on one core",
            57.0 * 32_767.0 * 4.0 * solve_time[0] / n,
            57.0 * 32_767.0 * 4.0 * solve_time[1] / n
        );
    }

    // as the sweep runs: every subset of every grasp (the shortcuts pass certificates from
    // superset to subset, so a sample would not show them), rayon over the subsets of each level
    let settings = SweepSettings {
        costs: Cost::ALL.to_vec(),
        f_min: 0.1,
        shortcuts: true,
        solver: handsyn::force::SolverSettings::dense(),
    };
    let per_object = std::env::args().any(|a| a == "--per-object");
    // `--object NAME` (repeatable): those objects only, e.g. to profile one grasp class
    let args: Vec<String> = std::env::args().collect();
    let only: Vec<&str> = args
        .windows(2)
        .filter(|w| w[0] == "--object")
        .map(|w| w[1].as_str())
        .collect();
    let grasps: Vec<_> = grasps
        .iter()
        .filter(|g| only.is_empty() || only.contains(&g.object.as_str()))
        .collect();
    let t = Instant::now();
    let mut iterations = 0u64;
    for g in &grasps {
        let t_g = Instant::now();
        let r = sweep::sweep_grasp(
            &g.matrices,
            &stages::sweep_work::cones_of(g),
            &s,
            &all,
            &settings,
        );
        let its: u64 = r.iter().map(|x| x.iterations as u64).sum();
        iterations += its;
        if per_object {
            println!(
                "  {:<24} contacts {:>2} e {:>2}: {:.2} s, {:.1} iterations per subset",
                g.object,
                g.placed.contacts.len(),
                g.matrices.e,
                t_g.elapsed().as_secs_f64(),
                its as f64 / all.len() as f64
            );
        }
    }
    let dt = t.elapsed().as_secs_f64();
    println!(
        "full default sweep ({} objects × {} subsets, FC + Ψ_f + Ψ_τ + Ψ_η, nominal stiffness) on {} threads: {:.1} s ({:.1} µs per subset, {} interior-point iterations){}",
        grasps.len(),
        all.len(),
        rayon::current_num_threads(),
        dt,
        1e6 * dt / (grasps.len() * all.len()) as f64,
        iterations,
        // the target is the whole default run's (README, Performance), not a few grasps'
        if only.is_empty() { "; the whole `handsyn run`, this sweep included, has a target of 30 s" } else { "" }
    );
    if sweep_only {
        return;
    }
    let out = root.join("target/sweep-sample.json");
    let keep: Vec<_> = problems.into_iter().step_by(7).collect();
    // the full sweep's time, for benches/cvxpy_compare.py's ratio of full-sweep times
    let sweep = json!({"seconds": dt, "threads": rayon::current_num_threads(), "objects": grasps.len(), "subsets": all.len()});
    std::fs::write(
        &out,
        serde_json::to_string(&json!({"problems": keep, "full_sweep": sweep})).unwrap(),
    )
    .unwrap();
    println!("wrote {} sampled problems to {}", keep.len(), out.display());
}
