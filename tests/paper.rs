//! The Gabiccini–Bicchi study with Santello's published synergies (../shared/reference): the
//! cherry (precision, 3 fingertip PCWF contacts) and the ashtray (power, 11 PCWF contacts) at
//! the shared mean posture, nominal stiffness, μ = 1.5, f_min = 0.1 N, w_e = 0; and the CSV
//! readers' validation.

mod common;

use handsyn::force::{ContactCone, Solver, SolverSettings};
use handsyn::grasp::{
    self, grasp_matrix, hand_jacobian, CenterKind, CenterRule, ContactKind, ContactRule, Cost,
    GraspMatrices, Layout,
};
use handsyn::hand::{Hand, HandPose};
use handsyn::linalg::RANK_RTOL;
use handsyn::sweep::{forward_mask, sweep_grasp, SubsetResult, SweepSettings};
use handsyn::synergy::{read_posture_csv, read_synergies_csv, ORTHONORMALITY_TOL};

fn hand() -> Hand {
    Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap()
}

fn joints(h: &Hand) -> Vec<String> {
    h.joint_names().iter().map(|s| s.to_string()).collect()
}

fn reference() -> std::path::PathBuf {
    common::shared().join("reference/santello-synergies")
}

/// (matrices, nested-forward results in order S1, S1–S2, …, S1–S15).
fn study(contacts: ContactRule) -> (GraspMatrices, Vec<SubsetResult>) {
    study_with(contacts, Solver::Dense, true)
}

/// [`study`] with a chosen solver, with or without the sweep's shortcuts.
fn study_with(
    contacts: ContactRule,
    solver: Solver,
    shortcuts: bool,
) -> (GraspMatrices, Vec<SubsetResult>) {
    let h = hand();
    let names = joints(&h);
    let s = read_synergies_csv(
        &reference().join("synergies.csv"),
        &names,
        ORTHONORMALITY_TOL,
    )
    .unwrap();
    let q = read_posture_csv(&reference().join("mean_posture.csv"), &names).unwrap();
    let layout = Layout {
        center: CenterRule::Rule(CenterKind::ContactEnds),
        contacts,
        ..Layout::default()
    };
    let pose = HandPose::new(&h, &q);
    let placed = grasp::place(&layout, &pose).unwrap();
    let g = grasp_matrix(&placed.contacts, &placed.center);
    let j = hand_jacobian(&pose, &placed.contacts, &placed.limbs);
    let m = GraspMatrices::new(g, j, grasp::Stiffness::NOMINAL, RANK_RTOL).unwrap();
    let cones: Vec<ContactCone> = placed.contacts.iter().map(ContactCone::from).collect();
    let masks: Vec<handsyn::sweep::Mask> = (1..=15).map(forward_mask).collect();
    let settings = SweepSettings {
        costs: Cost::ALL.to_vec(),
        f_min: 0.1,
        shortcuts,
        solver: SolverSettings::with_backend(solver),
    };
    let r = sweep_grasp(&m, &cones, &s, &masks, &settings);
    (m, r)
}

fn value(r: &SubsetResult, cost: Cost) -> Option<f64> {
    r.costs[cost].and_then(|c| c.value)
}

fn rel_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs())
}

#[test]
fn cherry_follows_the_papers_fig_6() {
    let (m, r) = study(ContactRule::Limbs(vec![
        "thumb.distal".into(),
        "index.distal".into(),
        "middle.distal".into(),
    ]));
    assert_eq!(
        (m.rank_g, m.c(), m.h(), m.e, m.p()),
        (6, 9, 3, 3, 0),
        "rank G, c, h, e, p (G §V-B)"
    );
    // e_s grows by one per synergy until it reaches e (generic data), then stays
    let k_e = r.iter().position(|x| x.e_s == m.e).expect("e_s reaches e") + 1;
    assert_eq!(k_e, m.e);
    for cost in [Cost::Force, Cost::Torque] {
        // Ψ_f, Ψ_τ: the admissible set {E_s y} grows with the nested subsets, so the minimum can
        // only fall; once e_s = e the range is range F's and the minimum is fixed
        let vals: Vec<Option<f64>> = r.iter().map(|x| value(x, cost)).collect();
        for k in 1..15 {
            if let (Some(a), Some(b)) = (vals[k - 1], vals[k]) {
                assert!(
                    b <= a * (1.0 + 1e-6),
                    "cost {cost:?}: s = {} → {}: {a} → {b}",
                    k,
                    k + 1
                );
            }
        }
        let at_e = vals[k_e - 1].expect("feasible at s = e");
        for k in k_e..=15 {
            assert!(
                rel_eq(vals[k - 1].unwrap(), at_e),
                "cost {cost:?} at s = {k}: {:?} vs {at_e}",
                vals[k - 1]
            );
        }
    }
    // Ψ_η = ‖Sᵀ τ‖: past s = e the admissible forces are fixed while Sᵀ gains rows, so the
    // minimum cannot fall; the paper's finding is that it is smallest at s = e
    let eta: Vec<Option<f64>> = r.iter().map(|x| value(x, Cost::SynergyTorque)).collect();
    let at_e = eta[k_e - 1].unwrap();
    for (k, v) in eta.iter().enumerate() {
        if let Some(v) = v {
            assert!(
                *v >= at_e * (1.0 - 1e-6),
                "Ψ_η at s = {} is {v} < {at_e} at s = e",
                k + 1
            );
        }
    }
    for k in k_e..15 {
        assert!(
            eta[k].unwrap() >= eta[k - 1].unwrap() * (1.0 - 1e-6),
            "Ψ_η falls past s = e at s = {}",
            k + 1
        );
    }
    assert!(
        eta[14].unwrap() > at_e * (1.0 + 1e-3),
        "Ψ_η grows past s = e"
    );
    // S square and orthonormal at s = n: ‖Sᵀτ‖ = ‖τ‖
    assert!(rel_eq(eta[14].unwrap(), value(&r[14], Cost::Torque).unwrap()));
}

#[test]
fn ashtray_force_cost_never_increases() {
    let (m, r) = study(ContactRule::Rule(ContactKind::All));
    assert_eq!(
        (m.rank_g, m.c(), m.h(), m.e, m.p()),
        (6, 33, 27, 15, 12),
        "rank G, c, h, e, p (G §V-B)"
    );
    let vals: Vec<Option<f64>> = r.iter().map(|x| value(x, Cost::Force)).collect();
    // nested ranges: min over a growing admissible set; once feasible, stays feasible
    let first = vals
        .iter()
        .position(Option::is_some)
        .expect("force-closure with all synergies");
    for k in first + 1..15 {
        let (a, b) = (
            vals[k - 1].unwrap(),
            vals[k].expect("feasible sets only grow"),
        );
        assert!(
            b <= a * (1.0 + 1e-6),
            "Ψ_f at s = {} → {}: {a} → {b}",
            k,
            k + 1
        );
    }
    assert!(
        rel_eq(value(&r[14], Cost::SynergyTorque).unwrap(), value(&r[14], Cost::Torque).unwrap()),
        "Ψ_η = Ψ_τ at s = n"
    );
    // a closed-form floor: 11 contacts, each f_n ≥ f_min = 0.1 N, so ‖f‖ ≥ 0.1 √11 N
    for v in vals.iter().flatten() {
        assert!(*v >= 0.1 * 11f64.sqrt() * (1.0 - 1e-9), "Ψ_f = {v} below 0.1·√11");
    }
    // the same curve by a second route: clarabel, every subset solved on its own (no
    // shortcuts); every status and every value agree
    let (_, again) = study_with(ContactRule::Rule(ContactKind::All), Solver::Clarabel, false);
    for (k, (a, b)) in r.iter().zip(&again).enumerate() {
        assert_eq!(a.force_closure, b.force_closure, "s = {}", k + 1);
        for cost in Cost::ALL {
            match (value(a, cost), value(b, cost)) {
                (Some(x), Some(y)) => assert!(
                    // both backends under the same stopping rules (see tests/dense_solver.rs)
                    (x - y).abs() <= 1e-8 * x.abs().max(y.abs()).max(1e-3),
                    "s = {} cost {cost:?}: dense {x}, clarabel {y}",
                    k + 1
                ),
                (x, y) => assert_eq!(x.is_some(), y.is_some(), "s = {} cost {cost:?}", k + 1),
            }
        }
    }
}

#[test]
fn synergy_files_are_validated() {
    let h = hand();
    let names = joints(&h);
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(reference().join("synergies.csv")).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let err = |p: &std::path::Path| {
        read_synergies_csv(p, &names, ORTHONORMALITY_TOL)
            .unwrap_err()
            .to_string()
    };
    // one entry (TA, S2) perturbed by 1e-3: not orthonormal, and the message says by how much
    // (S2's inner products move by ~1e-3 × the other columns' TA entries) and where
    let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
    let mut fields: Vec<String> = lines[3].split(',').map(str::to_owned).collect();
    fields[2] = format!("{}", fields[2].parse::<f64>().unwrap() + 1e-3);
    lines[3] = fields.join(",");
    let e = err(&write("off.csv", &lines.join("\n")));
    assert!(
        e.contains("not orthonormal: max |SᵀS − I| = ")
            && e.contains("e-4 > tolerance 1e-9")
            && e.contains("S2"),
        "{e}"
    );
    // a joint twice, a joint missing, an unknown joint, a bad number
    let mut dup = good.lines().map(str::to_owned).collect::<Vec<_>>();
    dup[2] = dup[1].clone();
    let e = err(&write("dup.csv", &dup.join("\n")));
    assert!(e.contains(":3:") && e.contains("appears twice"), "{e}");
    let missing: Vec<&str> = good.lines().filter(|l| !l.starts_with("LP,")).collect();
    let e = err(&write("missing.csv", &missing.join("\n")));
    assert!(e.contains("joints missing: LP"), "{e}");
    let e = err(&write("unknown.csv", &good.replacen("TR,", "XX,", 1)));
    assert!(
        e.contains(":2:") && e.contains("`XX` is not a joint"),
        "{e}"
    );
    let e = err(&write("nan.csv", &good.replacen("TR,-0.07", "TR,abc", 1)));
    assert!(
        e.contains(":2: column `S1`") && e.contains("not a finite number"),
        "{e}"
    );
    // postures: header and values
    let e = read_posture_csv(&write("p.csv", "joint,deg\nTR,1\n"), &names)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint,angle_rad"), "{e}");
    let q = read_posture_csv(&reference().join("mean_posture.csv"), &names).unwrap();
    assert!((q[0] + 0.98258656848236392).abs() < 1e-15);
}

/// `pipelines/paper.toml` with every synergy subset, at the nominal stiffness only (the full
/// file's nine stiffness points take ~90 s in release; the grid code is the same).
fn paper_pipeline_at_nominal(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::root().join("pipelines/paper.toml")).unwrap();
    let a = text.lines().find(|l| l.starts_with("k_ss = [")).unwrap();
    let b = text.lines().find(|l| l.starts_with("k_stru = [")).unwrap();
    let text = text
        .replace(a, "k_ss = [100.0]")
        .replace(b, "k_stru = [1.0]");
    let text = text.replace(
        "\"../datasets/paper\"",
        &format!("{:?}", common::root().join("datasets/paper")),
    );
    let p = dir.join("paper.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn paper_pipeline_writes_every_subset_of_both_grasps() {
    let tmp = tempfile::tempdir().unwrap();
    let pipeline = paper_pipeline_at_nominal(tmp.path());
    let reports = tmp.path().join("reports");
    let shared = reference();
    let args = [
        "run",
        pipeline.to_str().unwrap(),
        "--synergies",
        shared.to_str().unwrap(),
        "--reports",
        reports.to_str().unwrap(),
        "--quiet",
    ];
    let out = common::handsyn(&common::root(), &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = reports.join("paper");
    let df = handsyn::report::read_parquet(&dir.join("subsets.parquet")).unwrap();
    assert_eq!(
        df.height(),
        2 * 32_767,
        "every non-empty subset of 15 synergies, two objects"
    );
    let object = df.column("object").unwrap().str().unwrap().clone();
    let fc = df.column("force_closure").unwrap().bool().unwrap().clone();
    let mask = df.column("mask").unwrap().u64().unwrap().clone();
    let nf = df.column("nested_forward").unwrap().bool().unwrap().clone();
    let fwd: Vec<(String, u64, bool)> = (0..df.height())
        .filter(|&i| nf.get(i) == Some(true))
        .map(|i| {
            (
                object.get(i).unwrap().to_string(),
                mask.get(i).unwrap(),
                fc.get(i).unwrap(),
            )
        })
        .collect();
    assert_eq!(fwd.len(), 30, "15 nested-forward subsets per object");
    // the cherry is force-closure with S1 alone (as in the paper); the synergies and posture
    // came from the files: the postures report holds the file's posture for both objects
    assert!(fwd.contains(&("cherry".into(), 1, true)));
    let post = handsyn::report::read_parquet(&dir.join("postures.parquet")).unwrap();
    assert_eq!(post.height(), 2);
    let tr = post.column("TR_rad").unwrap().f64().unwrap().clone();
    assert!((0..2).all(|i| (tr.get(i).unwrap() + 0.98258656848236392).abs() < 1e-15));
    let syn = handsyn::report::read_parquet(&dir.join("synergies.parquet")).unwrap();
    let s1 = syn.column("S1").unwrap().f64().unwrap().clone();
    assert!((s1.get(0).unwrap() + 0.078923305969014632).abs() < 1e-15);
    // a second run has nothing to do
    let again = common::handsyn(&common::root(), &args[..args.len() - 1]);
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.status.success() && text.contains("sweep: up to date"),
        "{text}"
    );
}

#[test]
fn paper_pipeline_needs_a_synergy_folder() {
    let out = common::handsyn(
        &common::root(),
        &["run", "pipelines/paper.toml", "--dry-run"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--synergies DIR"),
        "{err}"
    );
    // a synergy matrix that is not orthonormal stops the run before anything is written
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("syn");
    std::fs::create_dir(&dir).unwrap();
    let good = std::fs::read_to_string(reference().join("synergies.csv")).unwrap();
    std::fs::write(
        dir.join("synergies.csv"),
        good.replacen("TR,-0.07", "TR,-0.08", 1),
    )
    .unwrap();
    std::fs::copy(
        reference().join("mean_posture.csv"),
        dir.join("mean_posture.csv"),
    )
    .unwrap();
    let reports = tmp.path().join("reports");
    let out = common::handsyn(
        &common::root(),
        &[
            "run",
            "pipelines/paper.toml",
            "--synergies",
            dir.to_str().unwrap(),
            "--reports",
            reports.to_str().unwrap(),
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && err.contains("synergies.csv:1: synergy columns are not orthonormal"),
        "{err}"
    );
    assert!(
        common::files_below(&reports)
            .iter()
            .all(|p| !p.extension().is_some_and(|e| e == "parquet")),
        "no report written"
    );
    // import and pca both write synergies: refused when the pipeline loads
    let both = tmp.path().join("both.toml");
    std::fs::write(&both, format!("name = \"both\"\ndataset = {:?}\n[[stage]]\nname = \"import\"\n[[stage]]\nname = \"pca\"\n", common::root().join("datasets/paper"))).unwrap();
    let out = common::handsyn(
        &common::root(),
        &["run", both.to_str().unwrap(), "--dry-run"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && err.contains("stage[1].name")
            && err.contains("both write `synergies`"),
        "{err}"
    );
}

/// The cherry has e = h = 3: range F is all of N(G) at every stiffness, so the full set's force
/// closure and costs cannot depend on k_ss or k_stru. Checked at the paper pipeline's nine
/// stiffness points: range F (our SVD) against A (the null space of G), and G F against ‖G‖‖F‖.
/// (A Golub–Kahan SVD that returned a wrong Σ for F at k_ss = 316 put the full set's margin
/// 2 % off there and only there.)
#[test]
fn the_cherrys_active_internal_forces_are_all_of_n_g_at_every_stiffness_point() {
    use handsyn::linalg::{column_basis, largest_principal_angle};
    let h = hand();
    let names = joints(&h);
    let q = read_posture_csv(&reference().join("mean_posture.csv"), &names).unwrap();
    let layout = Layout {
        center: CenterRule::Rule(CenterKind::ContactEnds),
        contacts: ContactRule::Limbs(vec!["thumb.distal".into(), "index.distal".into(), "middle.distal".into()]),
        ..Layout::default()
    };
    let pose = HandPose::new(&h, &q);
    let placed = grasp::place(&layout, &pose).unwrap();
    let g = grasp_matrix(&placed.contacts, &placed.center);
    let j = hand_jacobian(&pose, &placed.contacts, &placed.limbs);
    let points = [(1.0, 10.0), (1.0, 31.6), (1.0, 100.0), (1.0, 316.0), (1.0, 1000.0), (0.1, 100.0), (0.316, 100.0), (3.16, 100.0), (10.0, 100.0)];
    for (k_stru, k_ss) in points {
        let m = GraspMatrices::new(g.clone(), j.clone(), grasp::Stiffness::new(k_stru, k_ss).unwrap(), RANK_RTOL).unwrap();
        assert_eq!((m.e, m.h()), (3, 3), "k_stru {k_stru}, k_ss {k_ss}");
        let angle = largest_principal_angle(&column_basis(&m.f, RANK_RTOL), &m.a);
        assert!(angle < 1e-12, "k_stru {k_stru}, k_ss {k_ss}: range F is {angle:e} rad from N(G)");
        let gf = (&m.g * &m.f).norm() / (m.g.norm() * m.f.norm());
        assert!(gf < 1e-14, "k_stru {k_stru}, k_ss {k_ss}: ‖G F‖ = {gf:e} ‖G‖‖F‖");
    }
}
