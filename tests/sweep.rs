//! The sweep: its shortcuts against solving every subset independently, the structure the
//! results must have, and byte-identical reports for any thread count.

mod common;

use handsyn::dataset::{ingest, Dataset};
use handsyn::grasp::Cost;
use handsyn::report::read_parquet;
use handsyn::stages;
use handsyn::sweep::{self, minimal_force_closure, subsets, SubsetFamily, SweepSettings};

fn setup() -> (Dataset, Vec<stages::grasps::ObjectGrasp>, nalgebra::DMatrix<f64>) {
    let ds = Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let p = handsyn::synergy::pca(&ing.pca_postures(), 15).unwrap();
    let s = nalgebra::DMatrix::from_fn(15, 15, |i, k| p.synergies[k][i]);
    let grasps =
        stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    (ds, grasps, s)
}

/// Equal to the solver's tolerance: a shortcut row holds either its own solve's answer (bit for
/// bit), the full set's at e_s = e (the same subspace in another basis: equal to the 1e-10 gap
/// tolerance) or an inherited margin of exactly 0 (the solver's own is within its 1e-10
/// feasibility tolerance of 0). 1e-9 leaves a factor of ten.
fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs())),
        (None, None) => true,
        _ => false,
    }
}

#[test]
fn shortcuts_agree_with_solving_every_subset_independently() {
    let (_, grasps, s) = setup();
    // a mix of sizes: nested, singles, and every subset of S1–S5 with S6 and S7 added
    let mut masks = subsets(
        15,
        &[
            SubsetFamily::NestedForward,
            SubsetFamily::NestedBackward,
            SubsetFamily::Singles,
        ],
    )
    .unwrap();
    masks.extend((1..32u64).map(|m| m | 0b110_0000));
    masks.sort_unstable();
    masks.dedup();
    let fast = SweepSettings {
        costs: Cost::ALL.to_vec(),
        f_min: 0.1,
        shortcuts: true,
        solver: handsyn::force::SolverSettings::dense(),
    };
    let plain = SweepSettings {
        shortcuts: false,
        ..fast.clone()
    };
    let (mut total_certified, mut total_inherited) = (0, 0);
    for name in ["cherry", "ashtray", "scissors", "hammer", "golf_ball"] {
        let g = grasps.iter().find(|g| g.object == name).unwrap();
        let cones = stages::sweep_work::cones_of(g);
        let a = sweep::sweep_grasp(&g.matrices, &cones, &s, &masks, &fast);
        let b = sweep::sweep_grasp(&g.matrices, &cones, &s, &masks, &plain);
        let mut shortcut_rows = 0;
        let mut certified = 0;
        for (x, y) in a.iter().zip(&b) {
            let what = format!("{name} {}", sweep::subset_name(x.mask));
            assert_eq!(
                (x.mask, x.e_s, x.force_closure, x.fc_status),
                (y.mask, y.e_s, y.force_closure, y.fc_status),
                "{what}"
            );
            assert!(
                close(x.margin, y.margin),
                "{what}: margin {:?} vs {:?}",
                x.margin,
                y.margin
            );
            for i in Cost::ALL {
                let (cx, cy) = (x.costs[i].unwrap(), y.costs[i].unwrap());
                assert_eq!(
                    cx.status, cy.status,
                    "{what} cost {i:?}: {:?} vs {:?}",
                    cx.status, cy.status
                );
                assert!(
                    close(cx.value, cy.value),
                    "{what} cost {i:?}: {:?} vs {:?}",
                    cx.value,
                    cy.value
                );
            }
            if x.e_s == g.matrices.e || x.e_s == 0 {
                shortcut_rows += 1;
            }
            // not force-closure, costs proven infeasible by the force-closure dual: fewer
            // solves than the independent run, the same statuses (checked above)
            if !x.force_closure && x.e_s > 0 && x.e_s < g.matrices.e && x.iterations < y.iterations
            {
                certified += 1;
            }
            // a superset one synergy larger was certified: no solve at all, margin exactly 0
            if !x.force_closure && x.e_s > 0 && x.e_s < g.matrices.e && x.iterations == 0 {
                assert_eq!(x.margin, Some(0.0), "{what}");
                total_inherited += 1;
            }
        }
        assert!(shortcut_rows > 0, "{name}: no row took a shortcut");
        total_certified += certified;
    }
    assert!(
        total_certified > 20,
        "only {total_certified} rows took the certificate"
    );
    assert!(
        total_inherited > 20,
        "only {total_inherited} rows inherited a superset's certificate"
    );
}

#[test]
fn results_have_the_structure_of_the_theory() {
    let (_, grasps, s) = setup();
    let masks = subsets(15, &[SubsetFamily::All]).unwrap();
    assert_eq!(masks.len(), 32_767);
    let few: Vec<sweep::Mask> = masks
        .iter()
        .copied()
        .filter(|m| m & !0b11111 == 0)
        .collect(); // all subsets of S1–S5
    let settings = SweepSettings {
        costs: vec![Cost::Force],
        f_min: 0.1,
        shortcuts: true,
        solver: handsyn::force::SolverSettings::dense(),
    };
    for name in ["cherry", "ashtray", "credit_card"] {
        let g = grasps.iter().find(|g| g.object == name).unwrap();
        let r = sweep::sweep_grasp(
            &g.matrices,
            &stages::sweep_work::cones_of(g),
            &s,
            &few,
            &settings,
        );
        // force closure is upward-closed, and growing a subset never raises the optimal Ψ_f
        for a in &r {
            for b in r
                .iter()
                .filter(|b| b.mask != a.mask && b.mask & a.mask == a.mask)
            {
                assert!(
                    !a.force_closure || b.force_closure,
                    "{name}: {} is FC but its superset {} is not",
                    a.mask,
                    b.mask
                );
                if let (Some(va), Some(vb)) = (a.costs[Cost::Force].unwrap().value, b.costs[Cost::Force].unwrap().value)
                {
                    assert!(
                        vb <= va * (1.0 + 1e-6),
                        "{name}: Ψ_f({}) = {vb} > Ψ_f({}) = {va}",
                        b.mask,
                        a.mask
                    );
                }
                assert!(b.e_s >= a.e_s);
            }
            // costs not asked for are not computed
            assert!(a.costs[Cost::Torque].is_none() && a.costs[Cost::SynergyTorque].is_none());
        }
        // the antichain: brute force over the visited subsets
        let anti = minimal_force_closure(&r);
        for x in &r {
            let minimal = x.force_closure
                && !r
                    .iter()
                    .any(|y| y.force_closure && y.mask != x.mask && y.mask & x.mask == y.mask);
            assert_eq!(anti.contains(&x.mask), minimal, "{name} {}", x.mask);
        }
    }
}

#[test]
fn reports_are_byte_identical_for_one_and_two_threads() {
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_handsyn"))
            .args([
                "run",
                common::QUICK,
                "--quiet",
                "--reports",
                tmp.path().to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(common::root())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let dir = tmp.path().join("santello-synthetic");
        bytes.push(
            ["subsets.parquet", "summary.parquet"].map(|f| std::fs::read(dir.join(f)).unwrap()),
        );
        if threads == "2" {
            let df = read_parquet(&dir.join("subsets.parquet")).unwrap();
            // 57 objects × (15 nested-forward + 15 nested-backward + 15 singles − 3 shared)
            assert_eq!(df.height(), 57 * 42);
            let fwd = df.column("nested_forward").unwrap().bool().unwrap();
            assert_eq!(
                (0..df.height())
                    .filter(|&i| fwd.get(i) == Some(true))
                    .count(),
                57 * 15
            );
        }
    }
    assert!(
        bytes[0] == bytes[1],
        "reports differ between 1 and 2 threads"
    );
}

/// The subsets table written from results and read back (the shard merge's route) gives the
/// same results, exactly: every status, null and value, for every column both sides share.
#[test]
fn subsets_table_reads_back_what_was_written() {
    use handsyn::force::Status;
    use handsyn::stages::sweep_tables::{read_results, subsets_table, GraspSweep, ResultRow};
    use handsyn::sweep::{CostOutcome, Costs, SubsetResult};
    let cost = |value: Option<f64>, status| Some(CostOutcome { value, status });
    let results = vec![
        SubsetResult {
            mask: 1,
            e_s: 3,
            force_closure: true,
            margin: Some(0.125),
            fc_status: Status::Optimal,
            costs: Costs::from_fn(|c| match c {
                Cost::Force => cost(Some(1.5), Status::Optimal),
                Cost::Torque => None,
                Cost::SynergyTorque => cost(None, Status::Infeasible),
            }),
            iterations: 17,
            fallbacks: 0,
        },
        SubsetResult {
            mask: 0b101,
            e_s: 0,
            force_closure: false,
            margin: None,
            fc_status: Status::NumericalError,
            costs: Costs::from_fn(|c| match c {
                Cost::Force => cost(Some(2.0f64.sqrt()), Status::AlmostOptimal),
                Cost::Torque => cost(Some(-0.0), Status::Optimal),
                Cost::SynergyTorque => None,
            }),
            iterations: 0,
            fallbacks: 0,
        },
    ];
    let sweeps = vec![
        GraspSweep {
            object: "cherry".into(),
            k_ss: 100.0,
            k_stru: 0.316,
            results: results.clone(),
        },
        GraspSweep {
            object: "two words".into(),
            k_ss: 10.0,
            k_stru: 1.0,
            results: results[..1].to_vec(),
        },
    ];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("subsets.parquet");
    let mut out = handsyn::report::Output::table(path.clone(), subsets_table(&sweeps, 15));
    let tmp = handsyn::report::write_temp(&mut out).unwrap();
    handsyn::report::commit(&[(tmp, path.clone())]).unwrap();
    let expected: Vec<ResultRow> = sweeps
        .iter()
        .flat_map(|s| {
            s.results.iter().map(|r| ResultRow {
                object: s.object.clone(),
                k_ss: s.k_ss,
                k_stru: s.k_stru,
                result: r.clone(),
            })
        })
        .collect();
    assert_eq!(read_results(&path).unwrap(), expected);
}

/// The two solves of the default run that clarabel at its defaults ended with a numerical
/// error (softball S2+S5+S6+S7+S9+S10+S11+S12+S13+S14+S15 Ψ_τ, mask 30514; milk_jug mask 26098
/// Ψ_η): its retries (no equilibration, then stronger regularisation) settle them, and both
/// are infeasible, as an independent solver found them to 1e-11.
#[test]
fn the_solves_clarabel_lost_at_its_defaults_are_settled_by_its_retries() {
    let (_, grasps, s) = setup();
    let settings = SweepSettings {
        costs: Cost::ALL.to_vec(),
        f_min: 0.1,
        shortcuts: true,
        solver: handsyn::force::SolverSettings::dense(),
    };
    for (name, mask, cost) in [("softball", 30514u64, Cost::Torque), ("milk_jug", 26098, Cost::SynergyTorque)] {
        let g = grasps.iter().find(|g| g.object == name).unwrap();
        let cones = stages::sweep_work::cones_of(g);
        let r = &sweep::sweep_grasp(&g.matrices, &cones, &s, &[mask], &settings)[0];
        let c = r.costs[cost].unwrap();
        assert_eq!(c.status, handsyn::force::Status::Infeasible, "{name} {mask}: {r:?}");
        assert!(c.value.is_none());
        for other in r.costs.computed() {
            assert!(!other.status.failed(), "{name} {mask}: {r:?}");
        }
    }
}
