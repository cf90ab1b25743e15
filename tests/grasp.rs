//! Hand kinematics, grasp matrices and internal-force subspaces against independent references.

mod common;

use common::Lcg;
use nalgebra::DMatrix as Mat;
use handsyn::grasp::{
    self, grasp_matrix, hand_jacobian, CenterKind, CenterRule, Contact, ContactModel, ContactRule,
    GraspMatrices, Layout,
};
use handsyn::hand::{Hand, HandPose};
use handsyn::linalg::{largest_principal_angle, rank, RANK_RTOL};
use nalgebra::{Matrix3, Vector3};

fn paradigmatic() -> Hand {
    Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap()
}

/// Santello's mean posture on the 15 joints (shared reference), in hand order.
fn santello_posture(hand: &Hand) -> Vec<f64> {
    let text = std::fs::read_to_string(
        common::shared().join("reference/santello-synergies/mean_posture.csv"),
    )
    .unwrap();
    let mut q = vec![f64::NAN; hand.n_joints()];
    for line in text.lines().skip(1) {
        let (j, v) = line.split_once(',').unwrap();
        q[hand.joint_index(j).unwrap()] = v.parse().unwrap();
    }
    q
}

fn layout(limbs: &[&str]) -> Layout {
    Layout {
        center: CenterRule::Rule(CenterKind::ContactEnds),
        contacts: ContactRule::Limbs(limbs.iter().map(|s| s.to_string()).collect()),
        ..Layout::default()
    }
}

fn matrices(hand: &Hand, q: &[f64], l: &Layout) -> GraspMatrices {
    let pose = HandPose::new(hand, q);
    let placed = grasp::place(l, &pose).unwrap();
    let g = grasp_matrix(&placed.contacts, &placed.center);
    let j = hand_jacobian(&pose, &placed.contacts, &placed.limbs);
    GraspMatrices::new(g, j, grasp::Stiffness::NOMINAL, RANK_RTOL).unwrap()
}

const CHERRY: [&str; 3] = ["thumb.distal", "index.distal", "middle.distal"];
const ASHTRAY: [&str; 11] = [
    "thumb.proximal",
    "thumb.middle",
    "thumb.distal",
    "index.proximal",
    "index.distal",
    "middle.proximal",
    "middle.distal",
    "ring.proximal",
    "ring.distal",
    "little.proximal",
    "little.distal",
];

#[test]
fn cherry_and_ashtray_counts_match_the_paper() {
    let hand = paradigmatic();
    let q = santello_posture(&hand);
    let m = matrices(&hand, &q, &layout(&CHERRY));
    assert_eq!(
        (m.rank_g, m.c(), m.h(), m.e, m.p()),
        (6, 9, 3, 3, 0),
        "cherry: rank G, c, h, e, p"
    );
    let m = matrices(&hand, &q, &layout(&ASHTRAY));
    assert_eq!(
        (m.rank_g, m.c(), m.h(), m.e, m.p()),
        (6, 33, 27, 15, 12),
        "ashtray: rank G, c, h, e, p"
    );
}

fn random_posture(hand: &Hand, rng: &mut Lcg) -> Vec<f64> {
    hand.joints()
        .map(|j| j.limits[0] + rng.uniform() * (j.limits[1] - j.limits[0]))
        .collect()
}

/// Jacobians against central finite differences (1e-6 relative) at random postures, for a
/// point at a fixed fraction along every limb: linear rows against the point's motion,
/// angular rows against the motion of the limb's direction (ω × d).
fn check_jacobians(hand: &Hand, seed: u64) {
    let mut rng = Lcg(seed);
    let h = 1e-6;
    for _ in 0..5 {
        let q = random_posture(hand, &mut rng);
        let pose = HandPose::new(hand, &q);
        for (li, limb) in pose.limbs.iter().enumerate() {
            let s = 0.3 + 0.4 * rng.uniform();
            let at = |p: &HandPose| p.limbs[li].start + (p.limbs[li].end - p.limbs[li].start) * s;
            let p = at(&pose);
            let jac = pose.point_jacobian(li, &p);
            for l in 0..q.len() {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[l] += h;
                qm[l] -= h;
                let (pp, pm) = (HandPose::new(hand, &qp), HandPose::new(hand, &qm));
                let dp = (at(&pp) - at(&pm)) / (2.0 * h);
                let lin = Vector3::new(jac[l][0], jac[l][1], jac[l][2]);
                let scale = 1.0 + lin.norm();
                assert!(
                    (dp - lin).norm() < 1e-6 * scale,
                    "{} joint {l}: FD {dp:?} vs J {lin:?}",
                    limb.name
                );
                let d = pose.limbs[li].end - pose.limbs[li].start;
                let dd = ((pp.limbs[li].end - pp.limbs[li].start)
                    - (pm.limbs[li].end - pm.limbs[li].start))
                    / (2.0 * h);
                let w = Vector3::new(jac[l][3], jac[l][4], jac[l][5]);
                assert!(
                    (dd - w.cross(&d)).norm() < 1e-6 * (1.0 + d.norm()),
                    "{} joint {l}: angular part",
                    limb.name
                );
            }
        }
    }
}

#[test]
fn jacobians_match_finite_differences() {
    check_jacobians(&paradigmatic(), 1);
}

#[test]
fn a_second_hand_is_just_another_file() {
    let hand = Hand::load(&common::root().join("datasets/hands/three-finger.toml")).unwrap();
    assert_eq!(hand.n_joints(), 8);
    check_jacobians(&hand, 2);
    let q: Vec<f64> = hand
        .joints()
        .map(|j| 0.5 * (j.limits[0] + j.limits[1]))
        .collect();
    let tips: Vec<&str> = ["left.distal", "right.distal", "thumb.distal"].to_vec();
    let m = matrices(&hand, &q, &layout(&tips));
    assert_eq!((m.rank_g, m.c(), m.h()), (6, 9, 3));
    assert_eq!(m.h(), m.e + m.p());
}

#[test]
fn grasp_matrix_of_an_antipodal_pair_by_hand() {
    // contacts at (±r, 0, 0) about the origin, inward normals ∓x; PCWF
    let r = 20.0;
    let mk = |x: f64, n: Vector3<f64>| Contact {
        point: Vector3::new(x, 0.0, 0.0),
        frame: grasp::contact_frame(&n).unwrap(),
        model: ContactModel::Pcwf,
        mu: 1.0,
        mu_torsion: 1.0,
    };
    let contacts = [mk(r, -Vector3::x()), mk(-r, Vector3::x())];
    let g = grasp_matrix(&contacts, &Vector3::zeros());
    for (i, c) in contacts.iter().enumerate() {
        let rot: Matrix3<f64> = c.frame;
        // frame is right-handed with z = inward normal
        assert!((rot.determinant() - 1.0).abs() < 1e-12);
        assert!((rot.column(2) - if i == 0 { -Vector3::x() } else { Vector3::x() }).norm() < 1e-15);
        for k in 0..3 {
            let d: Vector3<f64> = rot.column(k).into_owned();
            let m = Vector3::new(c.point.x, 0.0, 0.0).cross(&d);
            for a in 0..3 {
                assert!((g[(a, 3 * i + k)] - d[a]).abs() < 1e-15);
                assert!((g[(3 + a, 3 * i + k)] - m[a]).abs() < 1e-12);
            }
        }
    }
    // the squeeze (equal and opposite normal forces) is internal: G f = 0
    let mut f = Mat::<f64>::zeros(6, 1);
    f[(2, 0)] = 1.0;
    f[(5, 0)] = 1.0;
    let w = &g * &f;
    assert!((0..6).all(|i| w[(i, 0)].abs() < 1e-12));
    // two point contacts cannot resist a torque about the line between them
    assert_eq!(rank(&g, RANK_RTOL), 5);
}

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut v: f64 = 0.0;
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v = v.max(m[(i, j)].abs());
        }
    }
    v
}

/// n × s matrix of the chosen columns of a random orthonormal basis.
fn columns(basis: &Mat<f64>, mask: u32) -> Mat<f64> {
    let cols: Vec<usize> = (0..basis.ncols())
        .filter(|k| mask & (1 << k) != 0)
        .collect();
    Mat::from_fn(basis.nrows(), cols.len(), |i, j| basis[(i, cols[j])])
}

fn random_orthonormal(n: usize, rng: &mut Lcg) -> Mat<f64> {
    let a = nalgebra::DMatrix::from_fn(n, n, |_, _| rng.uniform() - 0.5);
    let q = a.qr().q();
    Mat::from_fn(n, n, |i, j| q[(i, j)])
}

#[test]
fn stiffness_and_internal_force_subspaces() {
    let hand = paradigmatic();
    let q = santello_posture(&hand);
    let mut rng = Lcg(9);
    for limbs in [
        &CHERRY[..],
        &ASHTRAY[..],
        &[
            "thumb.distal",
            "index.distal",
            "index.proximal",
            "ring.distal",
        ][..],
    ] {
        let m = matrices(&hand, &q, &layout(limbs));
        let c = m.c();
        // K symmetric positive definite
        let asym = (0..c)
            .flat_map(|i| (0..c).map(move |j| (i, j)))
            .map(|(i, j)| (m.k[(i, j)] - m.k[(j, i)]).abs())
            .fold(0.0, f64::max);
        assert!(asym < 1e-12 * max_abs(&m.k));
        let eig: Vec<f64> = m.k.clone().symmetric_eigenvalues().iter().copied().collect();
        assert!(eig.iter().all(|&l| l > 0.0));
        // K (C_s + J C_q Jᵀ) = I
        let mut comp = &m.j * m.j.transpose() * (1.0 / m.k_ss);
        for i in 0..c {
            comp[(i, i)] += 1.0 / m.k_stru;
        }
        let resid = &m.k * &comp - Mat::<f64>::identity(c, c);
        assert!(max_abs(&resid) < 1e-9);
        // range F ⊆ N(G)
        assert!(max_abs(&(&m.g * &m.f)) < 1e-9 * max_abs(&m.f).max(1.0));
        // h = e + p (SPEC §4 identity for S = I)
        assert_eq!(m.h(), m.e + m.p(), "h = e + p for {limbs:?}");
        // E_s by both routes, for random subsets of a random orthonormal synergy basis
        let basis = random_orthonormal(15, &mut rng);
        for _ in 0..20 {
            let mask = 1 + (rng.uniform() * ((1u32 << 15) - 1) as f64) as u32;
            let s = columns(&basis, mask);
            let sub = m.synergy_subspace(&s);
            assert_eq!(
                sub.e_s(),
                sub.e_s_null.ncols(),
                "e_s by both routes, mask {mask:#x}"
            );
            let angle = largest_principal_angle(&sub.e_s, &sub.e_s_null);
            assert!(angle < 1e-8, "principal angle {angle} for mask {mask:#x}");
            assert_eq!(sub.e_s(), rank(&(&m.f * &s), RANK_RTOL));
            // derived motions: F S δσ = δf, δτ = Jᵀ δf, δη = Sᵀ δτ
            if sub.e_s() > 0 {
                let y: Vec<f64> = (0..sub.e_s()).map(|_| rng.uniform() - 0.5).collect();
                let d = m.derived_motions(&sub, &y);
                let sig = Mat::from_fn(d.d_sigma.len(), 1, |i, _| d.d_sigma[i]);
                let fs = &m.f * &s * &sig;
                for i in 0..c {
                    assert!(
                        (fs[(i, 0)] - d.d_f[i]).abs() < 1e-8 * (1.0 + d.d_f[i].abs()),
                        "F S δσ ≠ δf"
                    );
                }
                // δτ = Jᵀ δf with δf = F S δσ (checked above): Jᵀ of the test's own F S δσ, as
                // Jᵀ of d_f would carry the 1e-8 allowed there times ‖J‖ (mm)
                let tau = m.j.transpose() * &fs;
                for i in 0..15 {
                    assert!((tau[(i, 0)] - d.d_tau[i]).abs() < 1e-8 * (1.0 + tau[(i, 0)].abs()), "δτ = Jᵀ F S δσ: {} vs {}", tau[(i, 0)], d.d_tau[i]);
                    assert!((d.d_q[i] - (d.d_q_r[i] - d.d_tau[i] / m.k_ss)).abs() < 1e-12);
                }
                // congruence: δf = K (J δq_r − Gᵀ δξ_e) through the overall compliance, and
                // δf = k_stru (J δq − Gᵀ δξ_e) through the structural spring alone
                let dqr = Mat::from_fn(15, 1, |i, _| d.d_q_r[i]);
                let dq = Mat::from_fn(15, 1, |i, _| d.d_q[i]);
                let dxi = Mat::from_fn(6, 1, |i, _| d.d_xi_e[i]);
                let via_k = &m.k * (&m.j * &dqr - m.g.transpose() * &dxi);
                let via_s = (&m.j * &dq - m.g.transpose() * &dxi) * m.k_stru;
                for i in 0..c {
                    assert!(
                        (via_k[(i, 0)] - d.d_f[i]).abs() < 1e-7 * (1.0 + d.d_f[i].abs()),
                        "K congruence: {} vs {}",
                        via_k[(i, 0)],
                        d.d_f[i]
                    );
                    assert!(
                        (via_s[(i, 0)] - d.d_f[i]).abs() < 1e-7 * (1.0 + d.d_f[i].abs()),
                        "C_s congruence: {} vs {}",
                        via_s[(i, 0)],
                        d.d_f[i]
                    );
                }
            }
        }
        // the full set: e_s = e and p_s = p
        let full = m.synergy_subspace(&Mat::identity(15, 15));
        assert_eq!((full.e_s(), full.p_s()), (m.e, m.p()));
    }
}

/// The flat hand, computed from the geometry: on the paradigmatic hand it is q = 0 at every
/// joint (the D-H rows put every link along the palm's y at zero), inside every limit, and the
/// forward kinematics there lay every limb of non-zero length along y in the palm plane. On a
/// hand whose finger bases are turned (by Rz(β) about the palm normal, and by a flexion γ
/// about the finger's first flexion axis) it undoes the turn: the first joints read −β and −γ.
#[test]
fn flat_posture_lays_every_link_along_the_palm() {
    let hand = paradigmatic();
    let q = handsyn::hand::flat_posture(&hand);
    assert!(q.iter().all(|&x| x == 0.0), "{q:?}");
    for (j, x) in hand.joints().zip(&q) {
        assert!(j.limits[0] <= *x && *x <= j.limits[1], "{} = {x} not in {:?}", j.name, j.limits);
        assert!(!j.positive.is_empty(), "{} has no `positive` words", j.name);
    }
    let along_y = |hand: &Hand, q: &[f64]| {
        for l in HandPose::new(hand, q).limbs.iter().filter(|l| l.length() > 0.0) {
            let d = (l.end - l.start) / l.length();
            assert!((d - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12, "{}: {d:?}", l.name);
        }
    };
    along_y(&hand, &q);
    // turn the index's base by β about z (palm normal) and give the middle finger's base a
    // flexion γ about its first joint's axis: both are undone
    let (beta, gamma) = (0.3f64, -0.45f64);
    let mut turned = hand.clone();
    let rz = Matrix3::new(beta.cos(), -beta.sin(), 0.0, beta.sin(), beta.cos(), 0.0, 0.0, 0.0, 1.0);
    let rows = |m: Matrix3<f64>| [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]];
    let mat = |b: [[f64; 3]; 3]| Matrix3::new(b[0][0], b[0][1], b[0][2], b[1][0], b[1][1], b[1][2], b[2][0], b[2][1], b[2][2]);
    let (i_index, i_middle) = (1, 2);
    turned.finger[i_index].base_rotation = rows(rz * mat(hand.finger[i_index].base_rotation));
    let rz_g = Matrix3::new(gamma.cos(), -gamma.sin(), 0.0, gamma.sin(), gamma.cos(), 0.0, 0.0, 0.0, 1.0);
    turned.finger[i_middle].base_rotation = rows(mat(hand.finger[i_middle].base_rotation) * rz_g);
    let q = handsyn::hand::flat_posture(&turned);
    let first = |name: &str| q[turned.joint_index(name).unwrap()];
    assert!((first("IA") + beta).abs() < 1e-12, "IA = {}", first("IA"));
    assert!((first("MM") + gamma).abs() < 1e-12, "MM = {}", first("MM"));
    along_y(&turned, &q);
}

/// A profile whose glove reads the flat hand as zero (`zero = "flat-hand"`) adds the hand's
/// flat-hand angles to its offsets, in its own units: zero on the paradigmatic hand; on a hand
/// whose index base is turned by 0.3 rad, IA's offset is −0.3 rad (in degrees for a degrees
/// profile), the other joints' unchanged.
#[test]
fn a_flat_hand_zero_puts_the_flat_hand_into_the_offsets() {
    use handsyn::dataset::{GloveZero, Profile};
    let root = common::root();
    let hand = handsyn::hand::Hand::load(&root.join("datasets/hands/paradigmatic.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root.join("datasets/profiles/angles-15-deg.toml")).unwrap();
    let path = dir.path().join("flat.toml");
    std::fs::write(&path, text.replacen("on_limit = \"error\"", "on_limit = \"error\"\nzero = \"flat-hand\"", 1)).unwrap();
    let p = Profile::load(&path, &hand).unwrap();
    assert_eq!(p.zero, GloveZero::FlatHand);
    assert!(p.joints.iter().all(|j| j.offset == 0.0));
    let mut turned = hand.clone();
    let b = 0.3f64;
    // Rz(0.3) · the index's base rotation Rz(π/2)
    turned.finger[1].base_rotation = [[-b.sin(), -b.cos(), 0.0], [b.cos(), -b.sin(), 0.0], [0.0, 0.0, 1.0]];
    let p = Profile::load(&path, &turned).unwrap();
    let ia = turned.joint_index("IA").unwrap();
    for (k, j) in p.joints.iter().enumerate() {
        let want = if k == ia { -0.3f64.to_degrees() } else { 0.0 };
        assert!((j.offset - want).abs() < 1e-9, "joint {k}: {} vs {want}", j.offset);
    }
}

/// F is the unique matrix with G F = 0 and K J − F in range(K Gᵀ) (range K Gᵀ ∩ N(G) = {0}, K
/// being positive definite): both properties checked on every grasp of the default dataset,
/// against bases the test computes itself, to rounding. The straightforward
/// (I − K Gᵀ (G K Gᵀ)⁻¹ G) K J would square the condition number of Lᵀ Gᵀ and leave up to 1e-8
/// of F outside N(G) on some grasps.
#[test]
fn f_is_internal_and_differs_from_k_j_by_a_compliant_wrench_response_on_every_default_grasp() {
    use handsyn::dataset::{ingest, Dataset};
    let ds = Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let grasps = handsyn::stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    assert_eq!(grasps.len(), 57);
    for g in &grasps {
        let m = &g.matrices;
        let scale = m.g.norm() * m.f.norm();
        let gf = (&m.g * &m.f).norm();
        assert!(gf <= 1e-13 * scale, "{}: ‖G F‖ = {gf:e}, ‖G‖‖F‖ = {scale:e}", g.object);
        // K J − F minus its orthogonal projection onto range(K Gᵀ), by a QR of K Gᵀ (rank 6)
        let kgt = &m.k * m.g.transpose();
        let q = kgt.clone().qr().q();
        let d = &m.k * &m.j - &m.f;
        let outside = (&d - &q * (q.transpose() * &d)).norm();
        assert!(outside <= 1e-12 * (&m.k * &m.j).norm(), "{}: K J − F has {outside:e} outside range K Gᵀ", g.object);
    }
}

/// e_s without the SVD where the bound settles it: the same count as the basis's columns on
/// every default grasp, for synergy matrices whose first columns span N(F) (so the subsets
/// holding them lose rank and the bound must step aside) and for the rest (where it holds).
#[test]
fn the_dimension_of_the_active_internal_forces_is_the_bases_on_every_default_grasp() {
    use handsyn::dataset::{ingest, Dataset};
    let ds = Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let ing = ingest(&ds, &mut |_| {}).unwrap();
    let grasps = handsyn::stages::grasps::object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    let mut rng = Lcg(41);
    let (mut dropped, mut full) = (0, 0);
    for g in &grasps {
        let m = &g.matrices;
        let n = m.f.ncols();
        // N(F) first, then a random orthonormal completion
        let null = handsyn::linalg::null_space(&m.f, RANK_RTOL);
        let seed = Mat::from_fn(n, n, |i, j| if j < null.ncols() { null[(i, j)] } else { rng.uniform() - 0.5 });
        let q = seed.qr().q();
        let spill = m.null_spill(&q);
        for mask in (1u32..1 << n).step_by(89) {
            let s = columns(&q, mask);
            let want = m.active_internal_forces(&s).ncols();
            let sum: f64 = (0..n).filter(|k| mask & (1 << k) != 0).map(|k| spill[k]).sum();
            assert_eq!(m.active_internal_forces_dim(&s, sum), want, "{}: mask {mask:#x}", g.object);
            if s.ncols() <= m.e {
                if want < s.ncols() { dropped += 1 } else { full += 1 }
            }
        }
    }
    // both cases were met: subsets that lose rank to N(F), and subsets of full rank
    assert!(dropped > 50 && full > 1000, "{dropped} rank-deficient, {full} full-rank subsets");
}
