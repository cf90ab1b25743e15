//! The conic core against independent references: Han's LMI eigenvalues, closed forms,
//! grasps that provably are not force-closure, sampling bounds around each optimum, and
//! monotonicity in the internal-force subspace.

mod common;

use nalgebra::DMatrix as Mat;
use handsyn::force::{
    cone_margin, force_closure, log_det, ContactCone, ForceProblem, JointLimits, Objective, Solver,
    SolverSettings, Status,
};
use handsyn::grasp::{self, contact_frame, grasp_matrix, Contact, ContactModel};
use handsyn::linalg::{null_space, pinv, rank, RANK_RTOL};
use nalgebra::{DMatrix, Vector3};

use common::Lcg;

/// Han's LMI matrix P_i, written out here (SPEC §2; H-4…H-17).
fn han_matrix(model: ContactModel, mu: f64, mt: f64, f: &[f64]) -> DMatrix<f64> {
    match model {
        ContactModel::Fpc => DMatrix::from_element(1, 1, f[0]),
        ContactModel::Pcwf => {
            let a = mu * f[2];
            DMatrix::from_row_slice(3, 3, &[a, 0.0, f[0], 0.0, a, f[1], f[0], f[1], a])
        }
        ContactModel::Sfce => {
            let (v0, v1, v2) = (f[0] / mu, f[1] / mu, f[3] / mt);
            let n = f[2];
            DMatrix::from_row_slice(
                4,
                4,
                &[
                    n, 0.0, 0.0, v0, 0.0, n, 0.0, v1, 0.0, 0.0, n, v2, v0, v1, v2, n,
                ],
            )
        }
        ContactModel::Sfcl => {
            let mut p = DMatrix::zeros(6, 6);
            for (b, s) in [(0, 1.0), (3, -1.0)] {
                let a = mu * f[2] + s * mu / mt * f[3];
                let blk =
                    DMatrix::from_row_slice(3, 3, &[a, 0.0, f[0], 0.0, a, f[1], f[0], f[1], a]);
                p.view_mut((b, b), (3, 3)).copy_from(&blk);
            }
            p
        }
    }
}

const MODELS: [ContactModel; 4] = [
    ContactModel::Fpc,
    ContactModel::Pcwf,
    ContactModel::Sfce,
    ContactModel::Sfcl,
];

#[test]
fn cone_margins_are_the_smallest_eigenvalues_of_hans_lmi_matrices() {
    let mut rng = Lcg(3);
    for model in MODELS {
        for _ in 0..500 {
            let (mu, mt) = (
                0.2 + 2.0 * (rng.centered() + 0.5),
                0.5 + 5.0 * (rng.centered() + 0.5),
            );
            let f: Vec<f64> = (0..model.dims()).map(|_| 4.0 * rng.centered()).collect();
            let cone = ContactCone {
                model,
                mu,
                mu_torsion: mt,
            };
            let p = han_matrix(model, mu, mt, &f);
            let eig = p.clone().symmetric_eigen().eigenvalues;
            let lmin = eig.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(
                (cone_margin(&cone, &f) - lmin).abs() < 1e-12,
                "{model:?} {f:?}: {} vs {lmin}",
                cone_margin(&cone, &f)
            );
            if lmin > 0.0 {
                let ld = p.determinant().ln();
                assert!(
                    (log_det(&cone, &f) - ld).abs() < 1e-9 * (1.0 + ld.abs()),
                    "{model:?} log det"
                );
            }
        }
    }
}

fn contact(point: Vector3<f64>, normal: Vector3<f64>, model: ContactModel, mu: f64) -> Contact {
    Contact {
        point,
        frame: contact_frame(&normal).unwrap(),
        model,
        mu,
        mu_torsion: 2.0,
    }
}

/// f = G⁺ w + V z with V a basis of N(G).
fn problem(contacts: &[Contact], resultant: [f64; 6]) -> (ForceProblem, Mat<f64>) {
    let g = grasp_matrix(contacts, &Vector3::zeros());
    let w = Mat::from_fn(6, 1, |i, _| resultant[i]);
    let fp = pinv(&g, RANK_RTOL) * &w;
    let p = ForceProblem {
        cones: contacts.iter().map(ContactCone::from).collect(),
        f0: (0..fp.nrows()).map(|i| fp[(i, 0)]).collect(),
        basis: null_space(&g, RANK_RTOL),
        f_min: None,
        bounds: None,
        joints: None,
    };
    (p, g)
}

#[test]
fn antipodal_pair_minimal_squeeze_has_its_closed_form() {
    // contacts at (±r, 0, 0), inward normals ∓x, PCWF μ; lift W along y: each tangent carries
    // W/2 by the moment balance, so the least normal force is W/(2μ) each: Σ f_n = W/μ
    let (r, mu, w) = (30.0, 0.8, 5.0);
    let cs = [
        contact(
            Vector3::new(r, 0.0, 0.0),
            -Vector3::x(),
            ContactModel::Pcwf,
            mu,
        ),
        contact(
            Vector3::new(-r, 0.0, 0.0),
            Vector3::x(),
            ContactModel::Pcwf,
            mu,
        ),
    ];
    let (p, g) = problem(&cs, [0.0, w, 0.0, 0.0, 0.0, 0.0]);
    let sol = p.solve(&Objective::NormalSum(vec![1.0, 1.0]));
    assert_eq!(sol.status, Status::Optimal);
    assert!(
        (sol.objective.unwrap() - w / mu).abs() < 1e-6 * w / mu,
        "{:?} vs {}",
        sol.objective,
        w / mu
    );
    // the force produces the resultant
    let f = sol.f.unwrap();
    let fm = Mat::from_fn(6, 1, |i, _| f[i]);
    let res = &g * &fm;
    assert!(
        (res[(1, 0)] - w).abs() < 1e-7
            && (0..6).filter(|&i| i != 1).all(|i| res[(i, 0)].abs() < 1e-7)
    );
    // Gabiccini's Ψ_f with no load and f_n ≥ f_min: the least squeeze, ‖f‖ = √2 f_min
    let (mut p0, _) = problem(&cs, [0.0; 6]);
    p0.f_min = Some(0.1);
    let sol = p0.solve(&Objective::Norm(Mat::identity(6, 6)));
    assert!((sol.objective.unwrap() - 0.1 * 2f64.sqrt()).abs() < 1e-7);
    // an antipodal pair with friction cannot resist torque about its axis: not force closure
    let fc = force_closure(&p0.cones, &p0.basis, rank(&g, RANK_RTOL), &SolverSettings::clarabel());
    assert!(!fc.force_closure);
}

#[test]
fn grasps_that_are_not_force_closure() {
    // all normals parallel (+z), contacts spread in a plane: the squeeze cannot balance
    let pts = [
        Vector3::new(10.0, 0.0, 0.0),
        Vector3::new(-5.0, 8.0, 0.0),
        Vector3::new(-5.0, -8.0, 0.0),
        Vector3::new(0.0, 0.0, 0.0),
    ];
    let cs: Vec<Contact> = pts
        .iter()
        .map(|p| contact(*p, Vector3::z(), ContactModel::Pcwf, 1.0))
        .collect();
    let (p, g) = problem(&cs, [0.0; 6]);
    let fc = force_closure(&p.cones, &p.basis, rank(&g, RANK_RTOL), &SolverSettings::clarabel());
    assert!(!fc.force_closure);
    assert!(fc.margin.unwrap() <= 1e-7, "margin {:?}", fc.margin);
    // contacts on a line (the x axis), normals toward the axis from around it: rank G < 6
    let cs: Vec<Contact> = [
        (5.0, Vector3::y()),
        (-5.0, -Vector3::y()),
        (0.0, Vector3::z()),
        (8.0, -Vector3::z()),
    ]
    .iter()
    .map(|&(x, n)| contact(Vector3::new(x, 0.0, 0.0), n, ContactModel::Sfce, 1.0))
    .collect();
    let (p, g) = problem(&cs, [0.0; 6]);
    let r = rank(&g, RANK_RTOL);
    assert!(r < 6);
    let fc = force_closure(&p.cones, &p.basis, r, &SolverSettings::clarabel());
    assert!(!fc.force_closure);
}

/// A tetrahedral grasp: four PCWF contacts on a sphere of radius 20 mm, normals to the centre.
fn tetrahedron(model: ContactModel) -> Vec<Contact> {
    let s = 1.0 / 3f64.sqrt();
    [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ]
    .iter()
    .map(|v| {
        let d = Vector3::new(v[0], v[1], v[2]) * s;
        contact(d * 20.0, -d, model, 0.7)
    })
    .collect()
}

#[test]
fn tetrahedral_grasp_is_force_closure_for_every_model_with_friction() {
    for model in [ContactModel::Pcwf, ContactModel::Sfce, ContactModel::Sfcl] {
        let cs = tetrahedron(model);
        let (p, g) = problem(&cs, [0.0; 6]);
        let fc = force_closure(&p.cones, &p.basis, rank(&g, RANK_RTOL), &SolverSettings::clarabel());
        assert!(fc.force_closure, "{model:?}: {fc:?}");
        // the attained force has the reported margin and lies in N(G)
        let f = fc.f.unwrap();
        let t = fc.margin.unwrap();
        assert!(
            (p.min_margin(&f).min(
                p.cones
                    .iter()
                    .enumerate()
                    .map(|(i, k)| f[i * k.dims() + 2])
                    .fold(f64::INFINITY, f64::min)
            ) - t)
                .abs()
                < 1e-6
        );
    }
    // frictionless point contacts: four cannot hold an object (at least seven are needed)
    let cs = tetrahedron(ContactModel::Fpc);
    let (p, g) = problem(&cs, [0.0; 6]);
    assert!(
        !force_closure(&p.cones, &p.basis, rank(&g, RANK_RTOL), &SolverSettings::clarabel()).force_closure
    );
}

/// No feasible point near the optimum does better (convexity makes this a global check):
/// z* + ε d for random d, kept only where every constraint holds.
fn no_better_nearby(
    p: &ForceProblem,
    obj: &Objective,
    value: &dyn Fn(&[f64]) -> f64,
    feasible: &dyn Fn(&[f64]) -> bool,
) {
    let sol = p.solve(obj);
    assert!(sol.status.solved(), "{:?}", sol.status);
    let z = sol.z.unwrap();
    let best = sol.objective.unwrap();
    let mut rng = Lcg(17);
    let mut tried = 0;
    for k in 0..4000 {
        let eps = 10f64.powi(-(k % 4) - 1);
        let zz: Vec<f64> = z.iter().map(|v| v + eps * rng.centered()).collect();
        let f: Vec<f64> = (0..p.f0.len())
            .map(|i| p.f0[i] + (0..zz.len()).map(|j| p.basis[(i, j)] * zz[j]).sum::<f64>())
            .collect();
        if feasible(&f) {
            tried += 1;
            assert!(
                value(&f) >= best - 1e-6 * (1.0 + best.abs()),
                "{obj:?}: {} < optimum {best}",
                value(&f)
            );
        }
    }
    assert!(tried > 50, "too few feasible samples: {tried}");
}

#[test]
fn optima_are_not_beaten_by_nearby_feasible_forces() {
    let cs = tetrahedron(ContactModel::Pcwf);
    let (mut p, g) = problem(&cs, [0.0, 0.0, -3.0, 0.0, 10.0, 0.0]);
    let nrm = |f: &[f64]| (0..4).map(|i| f[3 * i + 2]).collect::<Vec<_>>();
    // Ψ_f with f_min
    p.f_min = Some(0.5);
    let pc = p.clone();
    let in_cones = move |f: &[f64]| pc.min_margin(f) >= 0.0 && nrm(f).iter().all(|&n| n >= 0.5);
    let fnorm = |f: &[f64]| f.iter().map(|v| v * v).sum::<f64>().sqrt();
    no_better_nearby(
        &p,
        &Objective::Norm(Mat::identity(12, 12)),
        &fnorm,
        &in_cones,
    );
    // Ψ_τ-like: a weighted norm ‖M f‖ with a random M
    let mut rng = Lcg(5);
    let m = Mat::from_fn(7, 12, |_, _| rng.centered());
    let mm = m.clone();
    let mnorm = move |f: &[f64]| {
        let v = &mm * Mat::from_fn(12, 1, |i, _| f[i]);
        (0..7).map(|i| v[(i, 0)] * v[(i, 0)]).sum::<f64>().sqrt()
    };
    no_better_nearby(&p, &Objective::Norm(m), &mnorm, &in_cones);
    // normal sum
    let w = vec![1.0, 2.0, 0.5, 1.0];
    let (pw, ww) = (p.clone(), w.clone());
    no_better_nearby(
        &p,
        &Objective::NormalSum(w),
        &move |f| pw.normal_sum(&ww, f),
        &in_cones,
    );
    // max-margin with bounds: value = min(cone margins, slacks) is maximal
    p.f_min = None;
    p.bounds = Some([-10.0, 10.0]);
    let pm = p.clone();
    let robust = move |f: &[f64]| -> f64 {
        let slack = f
            .iter()
            .map(|v| (v + 10.0).min(10.0 - v))
            .fold(f64::INFINITY, f64::min);
        -(pm.min_margin(f).min(slack))
    };
    let sol = p.solve(&Objective::MaxMargin);
    let t = sol.objective.unwrap();
    assert!(
        (robust(sol.f.as_ref().unwrap()) + t).abs() < 1e-6,
        "max-margin value is the smallest margin or slack"
    );
    // (maximizing t = minimizing −t)
    let neg = Objective::MaxMargin;
    let pm2 = p.clone();
    let check = |f: &[f64]| pm2.min_margin(f) >= 0.0 && f.iter().all(|v| v.abs() <= 10.0);
    let sol_z = sol.z.unwrap();
    let mut rng = Lcg(23);
    for _ in 0..2000 {
        let zz: Vec<f64> = sol_z.iter().map(|v| v + 1e-2 * rng.centered()).collect();
        let f: Vec<f64> = (0..12)
            .map(|i| p.f0[i] + (0..zz.len()).map(|j| p.basis[(i, j)] * zz[j]).sum::<f64>())
            .collect();
        if check(&f) {
            assert!(-robust(&f) <= t + 1e-6, "{neg:?}");
        }
    }
    // maxdet1 and maxdet2: the exponential-cone bound is tight (solver objective = value
    // computed from f by determinants), and no nearby feasible force does better
    let w = vec![1.0; 4];
    for (k, obj) in [Objective::MaxDet1(w.clone()), Objective::MaxDet2(w.clone())]
        .into_iter()
        .enumerate()
    {
        let pd = p.clone();
        let ww = w.clone();
        let value = move |f: &[f64]| {
            let base = pd.normal_sum(&ww, f) - pd.sum_log_det(f);
            if k == 1 {
                base - f
                    .iter()
                    .map(|v| (v + 10.0).ln() + (10.0 - v).ln())
                    .sum::<f64>()
            } else {
                base
            }
        };
        let pd2 = p.clone();
        let feas = move |f: &[f64]| pd2.min_margin(f) > 0.0 && f.iter().all(|v| v.abs() < 10.0);
        no_better_nearby(&p, &obj, &value, &feas);
    }
    let _ = g;
}

#[test]
fn infeasible_is_a_status_not_a_panic() {
    let cs = tetrahedron(ContactModel::Pcwf);
    let (mut p, _) = problem(&cs, [0.0; 6]);
    p.f_min = Some(5.0);
    p.bounds = Some([-1.0, 1.0]);
    let sol = p.solve(&Objective::Norm(Mat::identity(12, 12)));
    assert!(
        matches!(sol.status, Status::Infeasible | Status::AlmostInfeasible),
        "{:?}",
        sol.status
    );
    assert!(sol.f.is_none() && sol.objective.is_none());
    // joint limits that no admissible force meets
    let (mut p, _) = problem(&cs, [0.0, 0.0, 50.0, 0.0, 0.0, 0.0]);
    p.joints = Some(JointLimits {
        jt: Mat::identity(12, 12),
        tau_ext: vec![0.0; 12],
        lower: vec![-0.1; 12],
        upper: vec![0.1; 12],
    });
    let sol = p.solve(&Objective::Feasibility);
    assert!(
        matches!(sol.status, Status::Infeasible | Status::AlmostInfeasible),
        "{:?}",
        sol.status
    );
    // the unbounded max-margin problem (no bounds) says so
    let (p, _) = problem(&cs, [0.0; 6]);
    let sol = p.solve(&Objective::MaxMargin);
    assert!(
        matches!(sol.status, Status::Unbounded | Status::AlmostUnbounded),
        "{:?}",
        sol.status
    );
}

#[test]
fn growing_the_internal_force_subspace_helps_monotonically() {
    // the cherry at Santello's posture, nested-forward subsets of Santello's synergies
    let root = common::root();
    let hand = handsyn::hand::Hand::load(&root.join("datasets/hands/paradigmatic.toml")).unwrap();
    let read = |name: &str| {
        std::fs::read_to_string(
            common::shared()
                .join("reference/santello-synergies")
                .join(name),
        )
        .unwrap()
    };
    let mut q = vec![0.0; 15];
    for l in read("mean_posture.csv").lines().skip(1) {
        let (j, v) = l.split_once(',').unwrap();
        q[hand.joint_index(j).unwrap()] = v.parse().unwrap();
    }
    let mut s_full = Mat::<f64>::zeros(15, 15);
    for l in read("synergies.csv").lines().skip(1) {
        let mut it = l.split(',');
        let j = hand.joint_index(it.next().unwrap()).unwrap();
        for (k, v) in it.enumerate() {
            s_full[(j, k)] = v.parse().unwrap();
        }
    }
    let pose = handsyn::hand::HandPose::new(&hand, &q);
    let layout = grasp::Layout {
        center: grasp::CenterRule::Rule(grasp::CenterKind::ContactEnds),
        contacts: grasp::ContactRule::Limbs(
            ["thumb.distal", "index.distal", "middle.distal"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
        ),
        ..grasp::Layout::default()
    };
    let placed = grasp::place(&layout, &pose).unwrap();
    let g = grasp_matrix(&placed.contacts, &placed.center);
    let j = grasp::hand_jacobian(&pose, &placed.contacts, &placed.limbs);
    let m = grasp::GraspMatrices::new(g, j, grasp::Stiffness::new(1.0, 100.0).unwrap(), RANK_RTOL).unwrap();
    let cones: Vec<ContactCone> = placed.contacts.iter().map(ContactCone::from).collect();
    let mut prev_psi = f64::INFINITY;
    let mut prev_fc = false;
    for s in 1..=15 {
        let sub = m.synergy_subspace(&s_full.columns(0, s).into_owned());
        let fc = force_closure(&cones, &sub.e_s, m.rank_g, &SolverSettings::clarabel());
        assert!(
            !prev_fc || fc.force_closure,
            "force closure lost at s = {s}"
        );
        prev_fc = fc.force_closure;
        let p = ForceProblem {
            cones: cones.clone(),
            f0: vec![0.0; 9],
            basis: sub.e_s.clone(),
            f_min: Some(0.1),
            bounds: None,
            joints: None,
        };
        let sol = p.solve(&Objective::Norm(Mat::identity(9, 9)));
        if let Some(v) = sol.objective {
            assert!(
                v <= prev_psi * (1.0 + 1e-6),
                "Ψ_f grew from {prev_psi} to {v} at s = {s}"
            );
            prev_psi = v;
        } else {
            assert!(
                prev_psi.is_infinite(),
                "feasible at a smaller subset but {:?} at s = {s}",
                sol.status
            );
        }
    }
    assert!(prev_fc, "the cherry is force-closure with all synergies");

    // Gabiccini's costs with everything they return, at s = n (S square orthonormal)
    let sub = m.synergy_subspace(&s_full);
    let opt: Vec<_> = grasp::Cost::ALL
        .iter()
        .map(|&c| grasp::optimal_grasp_force(&m, &sub, &cones, c, 0.1, &SolverSettings::clarabel()))
        .collect();
    for o in &opt {
        assert_eq!(o.status, Status::Optimal, "{:?}", o.cost);
        let (f, tau, eta) = (
            o.f.as_ref().unwrap(),
            o.tau.as_ref().unwrap(),
            o.eta.as_ref().unwrap(),
        );
        // f = E_s y, τ = Jᵀ f, η = Sᵀ τ
        let y = o.y.as_ref().unwrap();
        for i in 0..9 {
            let ey: f64 = (0..y.len()).map(|k| sub.e_s[(i, k)] * y[k]).sum();
            assert!((ey - f[i]).abs() < 1e-12);
        }
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let value = o.value.unwrap();
        match o.cost {
            grasp::Cost::Force => assert!((norm(f) - value).abs() < 1e-9),
            grasp::Cost::Torque => assert!((norm(tau) - value).abs() < 1e-9),
            grasp::Cost::SynergyTorque => assert!((norm(eta) - value).abs() < 1e-9),
        }
        // the motions are those of δf = f
        let d = o.motions.as_ref().unwrap();
        assert!(d.d_f.iter().zip(f).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!(d
            .d_tau
            .iter()
            .zip(tau)
            .all(|(a, b)| (a - b).abs() < 1e-8 * (1.0 + b.abs())));
    }
    // with S square orthonormal ‖Sᵀ τ‖ = ‖τ‖: Ψ_η = Ψ_τ
    let (pt, pe) = (opt[1].value.unwrap(), opt[2].value.unwrap());
    assert!((pt - pe).abs() < 1e-6 * pt, "Ψ_τ {pt} vs Ψ_η {pe}");
}

/// min x subject to x ≥ 1.
fn at_least_one() -> handsyn::force::ConeProgram {
    use handsyn::force::{Affine, ConeProgram};
    let mut p = ConeProgram::new(1);
    p.q[0] = 1.0;
    p.nonneg(vec![Affine::var(1, 0).plus(-1.0, &Affine::constant(1, 1.0))]);
    p
}

/// min x₀ + x₁ subject to ‖(x₀, x₁)‖ ≤ 1: optimum −√2 at x = −(1, 1)/√2.
fn on_the_unit_disc() -> handsyn::force::ConeProgram {
    use handsyn::force::{Affine, ConeProgram};
    let mut p = ConeProgram::new(2);
    p.q = vec![1.0, 1.0];
    p.soc(vec![Affine::constant(2, 1.0), Affine::var(2, 0), Affine::var(2, 1)]);
    p
}

#[test]
fn both_backends_stop_where_the_one_set_of_tolerances_says() {
    let p = on_the_unit_disc();
    let exact = -std::f64::consts::SQRT_2;
    for backend in [Solver::Dense, Solver::Clarabel] {
        let tight = p.solve_with(&SolverSettings::with_backend(backend));
        let loose_rules = SolverSettings {
            tol_feas: 1e-3,
            tol_gap_abs: 1e-3,
            tol_gap_rel: 1e-3,
            ..SolverSettings::with_backend(backend)
        };
        let loose = p.solve_with(&loose_rules);
        for s in [&tight, &loose] {
            assert_eq!((s.status, s.backend), (Status::Optimal, backend));
        }
        // the default rules ask a gap of 1e-11 absolute: the optimum to that order
        assert!((tight.objective - exact).abs() < 1e-9, "{backend:?}: {}", tight.objective);
        // the loose rules stop earlier, and only as close as they ask
        assert!(
            loose.iterations < tight.iterations,
            "{backend:?}: {} vs {} iterations",
            loose.iterations,
            tight.iterations
        );
        assert!((loose.objective - exact).abs() < 1e-2, "{backend:?}: {}", loose.objective);
    }
    // an iteration limit below what the solve needs reaches the dense solver: it stops
    // unfinished and hands the program to clarabel (which, under the same cap, may need a
    // retry's four times as many; the answer counts the attempts whose answer it keeps)
    let capped = SolverSettings {
        max_iter: 2,
        ..SolverSettings::dense()
    };
    let c = p.solve_with(&capped);
    assert_eq!(c.backend, Solver::Clarabel, "{c:?}");
    assert!(c.iterations <= 2 + 8, "{c:?}");
}

#[test]
fn every_answer_names_its_backend_and_what_the_dense_solver_cannot_settle_goes_to_clarabel() {
    let p = at_least_one();
    let d = p.solve_with(&SolverSettings::dense());
    assert_eq!((d.status, d.backend), (Status::Optimal, Solver::Dense));
    assert!((d.x[0] - 1.0).abs() < 1e-9, "{:?}", d.x);
    let c = p.solve_with(&SolverSettings::clarabel());
    assert_eq!((c.status, c.backend), (Status::Optimal, Solver::Clarabel));
    // the same stopping rules as the dense solver's
    assert!((c.x[0] - 1.0).abs() < 1e-9, "{:?}", c.x);
    // a NaN in the data: the dense solver refuses it (setup error), clarabel has the last word
    let mut bad = at_least_one();
    bad.q[0] = f64::NAN;
    let b = bad.solve_with(&SolverSettings::dense());
    assert_eq!(b.backend, Solver::Clarabel, "{:?}", b.status);
    // the same through the force layer: a force problem's answer carries its backend
    let cones = [ContactCone {
        model: ContactModel::Pcwf,
        mu: 0.5,
        mu_torsion: 1.0,
    }];
    // f = (0, 0, 1) + z (0, 0, 1): feasible (any z ≥ −1)
    let problem = ForceProblem {
        cones: cones.to_vec(),
        f0: vec![0.0, 0.0, 1.0],
        basis: Mat::from_fn(3, 1, |i, _| (i == 2) as u8 as f64),
        f_min: None,
        bounds: None,
        joints: None,
    };
    for solver in [Solver::Dense, Solver::Clarabel] {
        let s = problem.solve_with(&Objective::Feasibility, &SolverSettings::with_backend(solver));
        assert_eq!((s.status, s.backend), (Status::Optimal, solver));
    }
    // no internal forces at all (a program without variables): the dense solver does not take
    // it, clarabel answers; no panic either way (f = f₀ is inside the cone)
    let fixed = ForceProblem {
        basis: Mat::zeros(3, 0),
        ..problem
    };
    for solver in [Solver::Dense, Solver::Clarabel] {
        let s = fixed.solve_with(&Objective::Feasibility, &SolverSettings::with_backend(solver));
        assert_eq!(s.backend, Solver::Clarabel, "{:?}", s.status);
    }
}
