//! Sweep benchmark: the default dataset's grasps at nominal stiffness, a sample of the 32,767
//! synergy subsets per object, force closure + Ψ_f + Ψ_τ + Ψ_η for each, solved one by one
//! (no shortcuts) to measure the time per problem, and with shortcuts to measure the sweep as
//! it runs. Extrapolates the full all-subsets sweep and writes the sampled problems with their
//! optimal values to `target/sweep-sample.json` for `benches/cvxpy_compare.py`.
//!
//! Run: `cargo bench --bench sweep` (then `python3 benches/cvxpy_compare.py`).

use std::time::Instant;

use handsyn::dataset::{ingest, Dataset};
use handsyn::force::{force_closure, ContactCone};
use handsyn::grasp::{optimal_grasp_force, Cost};
use handsyn::stages;
use handsyn::sweep::{self, SubsetFamily, SweepSettings};
use serde_json::json;

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let ds = Dataset::load(&root.join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let pca = handsyn::synergy::pca(&ing.pca_postures(), 15).unwrap();
    let s = faer::Mat::from_fn(15, 15, |i, k| pca.synergies[k][i]);
    let grasps = stages::grasps::analyse(&ds.hand, &ds.layouts, &ing.object_means(), 1.0, 100.0).unwrap();
    let all = sweep::subsets(15, &[SubsetFamily::All]);
    // every 331st subset: ~99 per object, all sizes
    let sample: Vec<u32> = all.iter().copied().step_by(331).collect();

    // one problem at a time, timed, no shortcuts
    let mut problems = Vec::new();
    let mut solve_time = 0.0;
    for g in &grasps {
        let cones: Vec<ContactCone> = stages::sweep::cones_of(g);
        for &mask in &sample {
            let cols: Vec<usize> = (0..15).filter(|k| mask & (1 << k) != 0).collect();
            let sm = faer::Mat::from_fn(15, cols.len(), |i, j| s[(i, cols[j])]);
            let sub = g.matrices.synergy_subspace(&sm);
            if sub.e_s() == 0 {
                continue;
            }
            let basis: Vec<Vec<f64>> = (0..sub.e_s.nrows()).map(|i| (0..sub.e_s.ncols()).map(|k| sub.e_s[(i, k)]).collect()).collect();
            let cone_json: Vec<_> = cones.iter().map(|c| json!({"model": c.model.as_str(), "mu": c.mu, "mu_torsion": c.mu_torsion})).collect();
            let t = Instant::now();
            let fc = force_closure(&cones, &sub.e_s, g.matrices.rank_g);
            let dt = t.elapsed().as_secs_f64();
            solve_time += dt;
            problems.push(json!({"kind": "fc", "object": g.object, "mask": mask, "cones": cone_json, "basis": basis, "value": fc.margin, "status": fc.status.as_str(), "rust_seconds": dt}));
            for cost in Cost::ALL {
                let w = match cost {
                    Cost::Force => faer::Mat::<f64>::identity(g.matrices.c(), g.matrices.c()),
                    Cost::Torque => g.matrices.j.transpose().to_owned(),
                    Cost::SynergyTorque => sm.transpose() * g.matrices.j.transpose(),
                };
                let weight: Vec<Vec<f64>> = (0..w.nrows()).map(|i| (0..w.ncols()).map(|k| w[(i, k)]).collect()).collect();
                let t = Instant::now();
                let o = optimal_grasp_force(&g.matrices, &sub, &cones, cost, 0.1);
                let dt = t.elapsed().as_secs_f64();
                solve_time += dt;
                problems.push(json!({"kind": cost.as_str(), "object": g.object, "mask": mask, "cones": cone_json, "basis": basis, "weight": weight, "f_min": 0.1, "value": o.value, "status": o.status.as_str(), "rust_seconds": dt}));
            }
        }
    }
    let per_problem = solve_time / problems.len() as f64;
    println!("{} problems solved one by one (clarabel through handsyn's builder): {:.3} ms per problem", problems.len(), 1e3 * per_problem);
    println!(
        "full sweep without shortcuts, extrapolated: 57 × 32,767 × 4 problems ≈ {:.0} s on one core",
        57.0 * 32_767.0 * 4.0 * per_problem
    );

    // as the sweep runs: shortcuts, rayon over subsets
    let settings = SweepSettings { costs: Cost::ALL.to_vec(), f_min: 0.1, shortcuts: true };
    let t = Instant::now();
    for g in &grasps {
        let _ = sweep::sweep_grasp(&g.matrices, &stages::sweep::cones_of(g), &s, &sample, &settings);
    }
    let dt = t.elapsed().as_secs_f64();
    let subsets_done = (grasps.len() * sample.len()) as f64;
    println!(
        "sweep with shortcuts on {} threads: {:.3} ms per subset (FC + 3 costs); full default sweep extrapolated ≈ {:.0} s (target: 60 s)",
        rayon::current_num_threads(),
        1e3 * dt / subsets_done,
        57.0 * 32_767.0 * dt / subsets_done
    );
    let out = root.join("target/sweep-sample.json");
    let keep: Vec<_> = problems.into_iter().step_by(7).collect();
    std::fs::write(&out, serde_json::to_string(&json!({"problems": keep})).unwrap()).unwrap();
    println!("wrote {} sampled problems to {}", keep.len(), out.display());
}
