//! The report stage: plots and the offline page of the default run, every image there, every
//! number on the page traceable to the Parquet reports (recomputed here independently).

mod common;

use std::collections::BTreeMap;

use handsyn::report::read_parquet;

/// The quick pipeline's reports, run once for every test here (which only read them).
fn default_run() -> &'static tempfile::TempDir {
    static RUN: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let reports = tmp.path().to_str().unwrap();
        common::ok(common::handsyn(&common::root(), &["run", common::QUICK, "--quiet", "--reports", reports]));
        tmp
    })
}

/// The values of every `attr="…"` in `html`.
fn attrs(html: &str, attr: &str) -> Vec<String> {
    let key = format!("{attr}=\"");
    html.match_indices(&key)
        .map(|(i, _)| html[i + key.len()..].split('"').next().unwrap().to_string())
        .collect()
}

#[test]
fn page_shows_every_plot_and_every_plot_is_a_real_image() {
    let tmp = default_run();
    let dir = tmp.path().join("santello-synthetic");
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    // self-contained: no address outside the folder
    for needle in ["http://", "https://", "//cdn", "src=\"/"] {
        assert!(!page.contains(needle), "the page refers to {needle}");
    }
    let srcs = attrs(&page, "src");
    // every plot written is on the page once, and every image of the page is a plot written
    let mut shown = srcs.clone();
    shown.sort();
    let mut written: Vec<String> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".svg"))
        .map(|f| format!("plots/{f}"))
        .collect();
    written.sort();
    assert_eq!(shown, written);
    for s in [
        "plots/scree.svg",
        "plots/synergy-S1.svg",
        "plots/hand-S1.svg",
        "plots/fc-map.svg",
        "plots/min-fc-size.svg",
        "plots/psi_f-cherry.svg",
        "plots/psi_eta-ashtray.svg",
    ] {
        assert!(srcs.iter().any(|x| x == s), "{s} not on the page");
    }
    for s in &srcs {
        let svg = std::fs::read_to_string(dir.join(s)).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{s}"
        );
        // its PNG twin decodes, at the SVG's size
        let png = dir.join(s.replace(".svg", ".png"));
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert!(
            svg.contains(&format!("width=\"{}\"", info.width))
                && svg.contains(&format!("height=\"{}\"", info.height)),
            "{s}: {}×{}",
            info.width,
            info.height
        );
        // not a blank canvas: some pixels are not white
        assert!(
            buf.chunks(3).filter(|p| p != &[255, 255, 255]).count() > 1000,
            "{s}: blank PNG"
        );
    }
    // axes carry units
    let psi = std::fs::read_to_string(dir.join("plots/psi_f-cherry.svg")).unwrap();
    assert!(
        psi.contains("optimal Ψ_f (N)") && psi.contains("number of synergies"),
        "axis labels"
    );
    let hand = std::fs::read_to_string(dir.join("plots/hand-S1.svg")).unwrap();
    assert!(
        hand.contains("x (mm)") && hand.contains("z (mm)"),
        "axis labels"
    );
}

#[test]
fn page_numbers_come_from_the_reports() {
    let tmp = default_run();
    let dir = tmp.path().join("santello-synthetic");
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    // trials: the trial rows of postures.parquet
    let post = read_parquet(&dir.join("postures.parquet")).unwrap();
    let level = post.column("level").unwrap().str().unwrap().clone();
    let trials = (0..post.height())
        .filter(|&i| level.get(i) == Some("trial"))
        .count();
    assert!(page.contains(&format!("<th class=\"l\">trials</th><td class=\"l\">{trials}</td>")));
    // one posture per trial under the last-sample rule, and the dataset's profile and rule
    assert!(page.contains(&format!("<th class=\"l\">postures in PCA</th><td class=\"l\">{trials} (one per trial)</td>")));
    assert!(page.contains("<th class=\"l\">profile</th><td class=\"l\">model-15 (model-15.toml)</td>"));
    assert!(page.contains("<th class=\"l\">posture rule</th><td class=\"l\">the last sample of each trial</td>"));
    // the synthetic data pass every check: an empty quality table, and the page says so
    let quality = read_parquet(&dir.join("quality.parquet")).unwrap();
    assert_eq!(quality.height(), 0);
    assert!(page.contains("0 warning(s), 0 note(s)") && page.contains("<p>No warnings.</p>"));
    // variance: S1's explained and cumulative shares, to one decimal
    let var = read_parquet(&dir.join("variance.parquet")).unwrap();
    let ex = var
        .column("explained_fraction")
        .unwrap()
        .f64()
        .unwrap()
        .get(1)
        .unwrap();
    let cu = var
        .column("cumulative_fraction")
        .unwrap()
        .f64()
        .unwrap()
        .get(1)
        .unwrap();
    assert!(page.contains(&format!(
        "<tr><td class=\"l\">S2</td><td>{:.1}</td><td>{:.1}</td></tr>",
        100.0 * ex,
        100.0 * cu
    )));
    // force-closure table: for each s, objects whose smallest force-closure subset has ≤ s
    // synergies, recomputed from summary.parquet's rows
    let sum = read_parquet(&dir.join("summary.parquet")).unwrap();
    let obj = sum.column("object").unwrap().str().unwrap().clone();
    let min = sum
        .column("min_force_closure_size")
        .unwrap()
        .u32()
        .unwrap()
        .clone();
    let mut by_object: BTreeMap<String, Option<u32>> = BTreeMap::new();
    for i in 0..sum.height() {
        by_object
            .entry(obj.get(i).unwrap().to_string())
            .or_insert(min.get(i));
    }
    assert_eq!(by_object.len(), 57);
    let mut row = String::from("<tr><td class=\"l\">k_ss = 100 N·mm/rad, k_stru = 1 N/mm</td>");
    for s in 1..=15u32 {
        row += &format!(
            "<td>{}</td>",
            by_object
                .values()
                .filter(|m| m.is_some_and(|k| k <= s))
                .count()
        );
    }
    row += &format!(
        "<td>{}</td></tr>",
        by_object.values().filter(|m| m.is_none()).count()
    );
    assert!(
        page.contains(&row),
        "force-closure row {row} not on the page"
    );
    // the slowest subsets: the largest iteration counts of subsets.parquet
    let sub = read_parquet(&dir.join("subsets.parquet")).unwrap();
    let it = sub.column("iterations").unwrap().u32().unwrap().clone();
    let most = (0..sub.height()).map(|i| it.get(i).unwrap()).max().unwrap();
    assert!(most > 0 && page.contains(&format!("<td>{most}</td></tr>")));
}

/// `grasps.parquet` as the grasps stage writes it comes back through its one reader (which
/// the page uses) exactly: every contact, count, stiffness, status and posture angle, bit for
/// bit, compared with the grasps computed in memory.
#[test]
fn grasps_table_comes_back_through_its_reader_bit_for_bit() {
    use handsyn::report::{commit, write_temp, Output};
    use handsyn::stages::grasps::{grasps_table, object_grasps, read_grasps};
    let ds = handsyn::dataset::Dataset::load(&common::root().join("datasets/santello-synthetic")).unwrap();
    let ing = handsyn::dataset::ingest(&ds, &mut |_| {}).unwrap();
    let grasps =
        object_grasps(&ds.hand, &ds.layouts, &ing.object_means(), handsyn::grasp::Stiffness::NOMINAL).unwrap();
    assert!(grasps.len() > 1);
    let joints = ds.hand.joint_names_owned();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grasps.parquet");
    let mut out = Output::table(path.clone(), grasps_table(&grasps, &joints));
    let tmp = write_temp(&mut out).unwrap();
    commit(&[(tmp, path.clone())]).unwrap();
    let back = read_grasps(&read_parquet(&path).unwrap(), &joints).unwrap();
    assert_eq!(back.len(), grasps.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (r, g) in back.iter().zip(&grasps) {
        assert_eq!(r.object, g.object);
        assert_eq!(r.status, g.status);
        assert_eq!(bits(&r.posture), bits(&g.posture));
        assert_eq!(bits(&r.center), bits(g.placed.center.as_slice()));
        let m = &g.matrices;
        assert_eq!(r.counts, [m.rank_g, m.c(), m.h(), m.e, m.p()].map(|x| x as u32));
        assert_eq!((r.k_stru.to_bits(), r.k_ss.to_bits()), (m.k_stru.to_bits(), m.k_ss.to_bits()));
        assert_eq!(r.contacts.len(), g.placed.contacts.len());
        for ((rc, k), limb) in r.contacts.iter().zip(&g.placed.contacts).zip(&g.limb_names) {
            assert_eq!(&rc.limb, limb);
            assert_eq!(rc.model, k.model.as_str());
            assert_eq!((rc.mu.to_bits(), rc.mu_torsion.to_bits()), (k.mu.to_bits(), k.mu_torsion.to_bits()));
            assert_eq!(bits(&rc.point), bits(k.point.as_slice()));
            let z: Vec<f64> = k.frame.column(2).iter().copied().collect();
            assert_eq!(bits(&rc.normal), bits(&z));
        }
    }
    // a table without one of its columns is refused, naming the column
    let mut cols = read_parquet(&path).unwrap();
    cols = handsyn::report::Table::new(
        cols.height(),
        cols.columns().iter().filter(|c| c.name() != "normal_y").cloned().collect(),
    );
    let e = read_grasps(&cols, &joints).unwrap_err().to_string();
    assert!(e.contains("normal_y"), "{e}");
}

/// The hand conventions' pictures and table under datasets/hands/ are what `handsyn hand`
/// draws from the hand file now (so they cannot drift from it), and the table gives every
/// joint its limits and its `positive` words.
#[test]
fn the_hand_conventions_in_the_repository_are_what_handsyn_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let root = common::root();
    let out = common::handsyn(
        &root,
        &["hand", "--hand", "datasets/hands/paradigmatic.toml", "--out", tmp.path().to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let hand = handsyn::hand::Hand::load(&root.join("datasets/hands/paradigmatic.toml")).unwrap();
    let mut stems = vec!["flat".to_string()];
    stems.extend(hand.joint_names_owned());
    for stem in &stems {
        let rel = format!("conventions/paradigmatic/{stem}.svg");
        let drawn = std::fs::read(tmp.path().join(&rel)).unwrap();
        let committed = std::fs::read(root.join("datasets/hands").join(&rel)).unwrap();
        assert!(drawn == committed, "datasets/hands/{rel} is not what `handsyn hand` draws: run it again");
        assert!(String::from_utf8(drawn).unwrap().contains("<svg"));
    }
    let md = std::fs::read_to_string(tmp.path().join("paradigmatic.md")).unwrap();
    assert_eq!(md, std::fs::read_to_string(root.join("datasets/hands/paradigmatic.md")).unwrap());
    for j in hand.joints() {
        let row = md.lines().find(|l| l.starts_with(&format!("| {} |", j.name))).unwrap();
        assert!(row.contains(&format!("[{}, {}]", j.limits[0], j.limits[1])) && row.contains(&j.positive), "{row}");
    }
}

/// Every object's grasp is drawn in its own section, which its row of the Grasps table links
/// to; the drawing is the hand at the object's posture (its limbs as the kinematics place
/// them), each contact's normal from its point 15 mm along grasps.parquet's normal, and the
/// centre.
#[test]
fn every_grasp_is_drawn_and_linked_from_its_row() {
    use handsyn::stages::grasps::read_grasps;
    use handsyn::stages::hand_figures::{grasp_sticks, NORMAL_MM};
    let tmp = default_run();
    let dir = tmp.path().join("santello-synthetic");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let hand = handsyn::hand::Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap();
    let grasps = read_grasps(&read_parquet(&dir.join("grasps.parquet")).unwrap(), &hand.joint_names_owned()).unwrap();
    let ids = attrs(&html, "id");
    let links = attrs(&html, "href");
    let drawn: Vec<String> = ids.iter().filter(|i| i.starts_with("grasp-") && *i != "grasp-drawings").cloned().collect();
    assert_eq!(drawn.len(), grasps.len());
    for id in &drawn {
        assert!(links.contains(&format!("#{id}")), "no link to {id}");
        assert!(dir.join(format!("plots/{id}.svg")).is_file() && dir.join(format!("plots/{id}.png")).is_file(), "{id}");
    }
    let g = &grasps[0];
    let s = grasp_sticks(&hand, g, None);
    let pose = handsyn::hand::HandPose::new(&hand, &g.posture);
    let limbs: Vec<_> = pose.limbs.iter().filter(|l| l.length() > 0.0).collect();
    let palm = &s.panels[0].segments;
    assert_eq!(palm.len(), limbs.len() + g.contacts.len() + 1);
    for (seg, l) in palm.iter().zip(&limbs) {
        assert_eq!((seg.0, seg.1, seg.2), ([l.start.x, l.start.y], [l.end.x, l.end.y], 0));
    }
    for (seg, k) in palm[limbs.len()..].iter().zip(&g.contacts) {
        assert_eq!(seg.0, [k.point[0], k.point[1]]);
        let len = ((seg.1[0] - seg.0[0]).powi(2) + (seg.1[1] - seg.0[1]).powi(2)).sqrt();
        let planar = NORMAL_MM * (k.normal[0].powi(2) + k.normal[1].powi(2)).sqrt();
        assert!((len - planar).abs() < 1e-9 && seg.2 == 1, "{len} vs {planar}");
    }
    let last = palm.last().unwrap();
    assert_eq!((last.0, last.1, last.2), ([g.center[0], g.center[1]], [g.center[0], g.center[1]], 2));
}

/// forces.parquet holds, for each grasp and cost, an optimum of the full synergy set: the same
/// Ψ the sweep reports for that subset, and forces that are what SPEC §6 asks of them, checked
/// here from the contacts of grasps.parquet alone: each force in its friction cone with its
/// normal part f_n ≥ f_min, no net wrench on the object (f is an internal force: Σ F_i = 0 and
/// Σ (p_i − o) × F_i + m_i = 0), Ψ_f = ‖f‖; and the table reads back as it was written.
#[test]
fn the_full_sets_optimal_forces_are_internal_in_their_cones_and_the_sweeps() {
    use handsyn::grasp::Cost;
    use handsyn::stages::forces::{forces_table, read_forces};
    use handsyn::stages::grasps::read_grasps;
    let dir = default_run().path().join("santello-synthetic");
    let hand = handsyn::hand::Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap();
    let grasps = read_grasps(&read_parquet(&dir.join("grasps.parquet")).unwrap(), &hand.joint_names_owned()).unwrap();
    let table = read_parquet(&dir.join("forces.parquet")).unwrap();
    let optima = read_forces(&table).unwrap();
    assert_eq!(optima.len(), grasps.len() * 3, "one optimum per object and cost");
    assert_eq!(read_forces(&forces_table(&optima)).unwrap(), optima);
    // the sweep's values of the full set (the quick pipeline's nested-forward S1…S15)
    let subsets = read_parquet(&dir.join("subsets.parquet")).unwrap();
    let col = |n: &str| subsets.column(n).unwrap().f64().unwrap();
    let (obj, size) = (subsets.column("object").unwrap().str().unwrap(), subsets.column("size").unwrap().u32().unwrap());
    let f_min = 0.1; // N, pipelines/quick.toml
    for o in &optima {
        let g = grasps.iter().find(|g| g.object == o.object).unwrap();
        assert_eq!(o.status, "optimal", "{} {:?}", o.object, o.cost);
        let row = (0..subsets.height()).find(|&i| obj.get(i) == Some(o.object.as_str()) && size.get(i) == Some(15)).unwrap();
        let name = ["psi_f_N", "psi_tau_Nmm", "psi_eta_Nmm"][Cost::ALL.iter().position(|c| *c == o.cost).unwrap()];
        assert_eq!(o.value, col(name).get(row), "{} {name}", o.object);
        let (mut net_f, mut net_m, mut norm2, mut scale) = ([0.0f64; 3], [0.0f64; 3], 0.0, 0.0f64);
        for (k, c) in g.contacts.iter().zip(&o.contacts) {
            let f = c.force.unwrap();
            let [tx, ty, fn_, mn] = c.components;
            let fn_ = fn_.unwrap();
            let dot = (0..3).map(|a| f[a] * k.normal[a]).sum::<f64>();
            assert!((dot - fn_).abs() < 1e-12, "F·n {dot} vs f_n {fn_}");
            assert!(fn_ >= f_min - 1e-8, "{} f_n {fn_}", o.object);
            let tangential = ((0..3).map(|a| (f[a] - dot * k.normal[a]).powi(2)).sum::<f64>()).sqrt();
            let (tx, ty) = (tx.unwrap_or(0.0), ty.unwrap_or(0.0));
            assert!((tangential - tx.hypot(ty)).abs() < 1e-12);
            match k.model.as_str() {
                "PCWF" => assert!(tangential <= k.mu * fn_ * (1.0 + 1e-8), "{} outside its cone", o.object),
                "SFCE" => {
                    let m = mn.unwrap_or(0.0);
                    assert!(((tx / k.mu).powi(2) + (ty / k.mu).powi(2) + (m / k.mu_torsion).powi(2)).sqrt() <= fn_ * (1.0 + 1e-8));
                }
                other => panic!("the quick pipeline's layouts use PCWF or SFCE, not {other}"),
            }
            let r: [f64; 3] = std::array::from_fn(|a| k.point[a] - g.center[a]);
            let m = mn.unwrap_or(0.0);
            let cross = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
            for a in 0..3 {
                net_f[a] += f[a];
                net_m[a] += cross[a] + m * k.normal[a];
            }
            norm2 += tx * tx + ty * ty + fn_ * fn_ + m * m;
            scale = scale.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt());
        }
        for a in 0..3 {
            assert!(net_f[a].abs() < 1e-9 * scale, "{}: net force {net_f:?}", o.object);
            assert!(net_m[a].abs() < 1e-9 * scale * 100.0, "{}: net moment {net_m:?}", o.object);
        }
        if o.cost == Cost::Force {
            let v = o.value.unwrap();
            assert!((norm2.sqrt() - v).abs() < 1e-12 * v, "{}: ‖f‖ {} vs Ψ_f {v}", o.object, norm2.sqrt());
        }
    }
}

/// Each grasp's drawing has the Ψ_f optimum's forces as arrows from the contact points, at the
/// figure's scale (the largest at most 25 mm, 1, 2 or 5 times a power of ten mm per N).
#[test]
fn the_grasp_drawings_carry_the_optimal_forces_as_arrows() {
    use handsyn::grasp::Cost;
    use handsyn::stages::forces::read_forces;
    use handsyn::stages::grasps::read_grasps;
    use handsyn::stages::hand_figures::{arrow_scale, grasp_sticks};
    let dir = default_run().path().join("santello-synthetic");
    let hand = handsyn::hand::Hand::load(&common::root().join("datasets/hands/paradigmatic.toml")).unwrap();
    let grasps = read_grasps(&read_parquet(&dir.join("grasps.parquet")).unwrap(), &hand.joint_names_owned()).unwrap();
    let optima = read_forces(&read_parquet(&dir.join("forces.parquet")).unwrap()).unwrap();
    let g = &grasps[0];
    let o = optima.iter().find(|o| o.object == g.object && o.cost == Cost::Force).unwrap();
    let forces: Vec<[f64; 3]> = o.contacts.iter().map(|c| c.force.unwrap()).collect();
    let scale = arrow_scale(forces.iter().copied()).unwrap();
    let largest = forces.iter().map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()).fold(0.0, f64::max);
    assert!(scale * largest <= 25.0 && scale * largest > 25.0 / 5.0, "{scale} mm/N for {largest} N");
    let mantissa = scale / 10f64.powf(scale.log10().floor());
    assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9), "{scale}");
    let plain = grasp_sticks(&hand, g, None);
    let s = grasp_sticks(&hand, g, Some((o, scale)));
    let arrow = plain.figures.len();
    assert_eq!(s.figures.len(), arrow + 1);
    assert!(s.figures[arrow].contains("Ψ_f"), "{}", s.figures[arrow]);
    for (panel, (u, v)) in s.panels.iter().zip([(0, 1), (1, 2)]) {
        let shafts: Vec<_> = panel.segments.iter().filter(|x| x.2 == arrow).collect();
        for (k, f) in g.contacts.iter().zip(&forces) {
            let (a, b) = ([k.point[u], k.point[v]], [k.point[u] + scale * f[u], k.point[v] + scale * f[v]]);
            assert!(
                shafts.iter().any(|x| x.0 == a && (x.1[0] - b[0]).abs() < 1e-9 && (x.1[1] - b[1]).abs() < 1e-9),
                "no arrow from {a:?} to {b:?}"
            );
        }
    }
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains(&format!("Ψ_f = {:.4} N at k_ss = 100 N·mm/rad, k_stru = 1 N/mm: optimal", o.value.unwrap())));
}
