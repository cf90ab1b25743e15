//! The page's synergy-analysis section: each group's scree plot side by side, the
//! reconstruction error per number of synergies with the number a reader would pick, and how
//! alike the sets of synergies are (a heat map); from `variance_by_group.parquet`,
//! `reconstruction.parquet`, `similarity.parquet` and `bootstrap.parquet`. Every number is read
//! from those tables.

use std::fmt::Write;

use crate::report::plots::{BarChart, HeatMap, LineChart, Series};
use crate::report::Table;

use super::columns::analysis as A;
use super::columns::synergies as Y;
use super::figures::Figures;
use super::names::{file_stem, html_escape as esc};
use super::page_tables::{f64s, strs, u32s};

/// The synergy analysis' tables, each present when its stage ran and wrote it.
#[derive(Default, Clone, Copy)]
pub struct AnalysisInputs<'a> {
    pub variance_by_group: Option<&'a Table>,
    pub reconstruction: Option<&'a Table>,
    pub similarity: Option<&'a Table>,
    pub bootstrap: Option<&'a Table>,
}

/// The bootstrap intervals of one scope's variance explained per component (fractions), in
/// component order; empty without a bootstrap.
pub(super) fn explained_intervals(b: Option<&Table>, group: Option<&str>) -> crate::Result<Vec<[f64; 2]>> {
    let Some(b) = b else { return Ok(Vec::new()) };
    let (scope, g, q) = (strs(b, A::SCOPE)?, strs(b, Y::GROUP)?, strs(b, A::QUANTITY)?);
    let (lo, hi) = (f64s(b, A::CI_LOW)?, f64s(b, A::CI_HIGH)?);
    Ok((0..b.height())
        .filter(|&i| q[i] == Y::EXPLAINED && scope[i] == if group.is_some() { A::GROUP } else { A::POOLED } && group.is_none_or(|x| g[i] == x))
        .map(|i| [lo[i].unwrap_or(f64::NAN), hi[i].unwrap_or(f64::NAN)])
        .collect())
}

/// The pooled bootstrap interval of each joint's loading on synergy `synergy` (e.g. `S1`), in
/// `joints` order; empty without a bootstrap.
pub(super) fn loading_intervals(b: Option<&Table>, synergy: &str, joints: &[String]) -> crate::Result<Vec<[f64; 2]>> {
    let Some(b) = b else { return Ok(Vec::new()) };
    let (scope, syn, q) = (strs(b, A::SCOPE)?, strs(b, Y::SYNERGY)?, strs(b, A::QUANTITY)?);
    let (lo, hi) = (f64s(b, A::CI_LOW)?, f64s(b, A::CI_HIGH)?);
    Ok(joints
        .iter()
        .map(|j| {
            (0..b.height())
                .find(|&i| scope[i] == A::POOLED && syn[i] == synergy && q[i] == j)
                .map(|i| [lo[i].unwrap_or(f64::NAN), hi[i].unwrap_or(f64::NAN)])
                .unwrap_or([f64::NAN; 2])
        })
        .collect())
}

/// One scope's reconstruction curve: (validation, [(k, rms rad)]) per validation, in table order.
type Curves = Vec<(String, Vec<(u32, f64)>)>;

/// Each scope's curves, keyed by its group (None: pooled), in table order.
fn curves(t: &Table) -> crate::Result<Vec<(Option<String>, Curves)>> {
    let (scope, group, val) = (strs(t, A::SCOPE)?, strs(t, Y::GROUP)?, strs(t, A::VALIDATION)?);
    let (k, rms) = (u32s(t, A::K)?, f64s(t, A::RMS)?);
    let mut out: Vec<(Option<String>, Curves)> = Vec::new();
    for i in 0..t.height() {
        let key = (scope[i] == A::GROUP).then(|| group[i].to_string());
        if out.last().is_none_or(|(g, _)| *g != key) {
            out.push((key, Vec::new()));
        }
        let cs = &mut out.last_mut().expect("just pushed").1;
        if cs.last().is_none_or(|(v, _)| v != val[i]) {
            cs.push((val[i].to_string(), Vec::new()));
        }
        if let (Some(k), Some(r)) = (k[i], rms[i]) {
            cs.last_mut().expect("just pushed").1.push((k, r));
        }
    }
    Ok(out)
}

/// The smallest k of a curve whose RMS error is at most `threshold` rad.
fn pick(curve: &[(u32, f64)], threshold: f64) -> Option<u32> {
    curve.iter().find(|(_, r)| *r <= threshold).map(|(k, _)| *k)
}

/// The section; nothing when no synergy analysis ran.
pub(super) fn page_analysis(page: &mut String, a: &AnalysisInputs, figs: &mut Figures) -> crate::Result<()> {
    if a.variance_by_group.is_none() && a.reconstruction.is_none() {
        return Ok(());
    }
    writeln!(page, "<h2 id=\"synergy-analysis\">Synergy analysis</h2>").unwrap();
    if let Some(v) = a.variance_by_group {
        group_screes(page, v, a.bootstrap, figs)?;
    }
    let mut k_pick = None;
    if let Some(r) = a.reconstruction {
        k_pick = reconstruction_section(page, r, figs)?;
    }
    if let Some(s) = a.similarity {
        similarity_section(page, s, k_pick, figs)?;
    }
    Ok(())
}

/// Each group's variance explained per component, a scree plot per group side by side.
fn group_screes(page: &mut String, v: &Table, boot: Option<&Table>, figs: &mut Figures) -> crate::Result<()> {
    let (by, group, syn) = (strs(v, Y::GROUP_BY)?, strs(v, Y::GROUP)?, strs(v, Y::SYNERGY)?);
    let (expl, cum) = (f64s(v, Y::EXPLAINED)?, f64s(v, Y::CUMULATIVE)?);
    let n_postures = v.column(Y::N_POSTURES).and_then(|c| c.u64()).map_err(|e| super::figures::bad(Y::N_POSTURES, e))?;
    let column = by.first().copied().unwrap_or("group");
    let mut groups: Vec<&str> = Vec::new();
    for g in &group {
        if !groups.contains(g) {
            groups.push(g);
        }
    }
    writeln!(page, "<p>Synergies per {} (<code>synergies_by_group.parquet</code>, <code>variance_by_group.parquet</code>): each {} its own PCA, its own mean posture. Variance explained by the first components (%), with the bootstrap interval where there is one:</p>", esc(column), esc(column)).unwrap();
    writeln!(page, "<table>\n<tr><th class=\"l\">{}</th><th>postures</th><th>S1</th><th>S2</th><th>S3</th><th>S1–S3</th></tr>", esc(column)).unwrap();
    let mut imgs = Vec::new();
    for g in &groups {
        let rows: Vec<usize> = (0..v.height()).filter(|&i| group[i] == *g).collect();
        let ci = explained_intervals(boot, Some(g))?;
        let cell = |k: usize| -> String {
            let Some(&i) = rows.get(k) else { return String::new() };
            let e = 100.0 * expl[i].unwrap_or(f64::NAN);
            match ci.get(k) {
                Some([lo, hi]) if lo.is_finite() => format!("{e:.1} [{:.1}, {:.1}]", 100.0 * lo, 100.0 * hi),
                _ => format!("{e:.1}"),
            }
        };
        let top3 = rows.get(2).and_then(|&i| cum[i]).map(|c| format!("{:.1}", 100.0 * c)).unwrap_or_default();
        let m = rows.first().and_then(|&i| n_postures.get(i)).unwrap_or(0);
        writeln!(page, "<tr><td class=\"l\">{}</td><td>{m}</td><td>{}</td><td>{}</td><td>{}</td><td>{top3}</td></tr>", esc(g), cell(0), cell(1), cell(2)).unwrap();
        let chart = BarChart {
            title: if ci.is_empty() { format!("{column} {g}: variance explained") } else { format!("{column} {g}: variance explained (bars: bootstrap interval)") },
            x_label: "synergy".into(),
            y_label: "variance explained (%)".into(),
            categories: rows.iter().map(|&i| syn[i].to_string()).collect(),
            values: rows.iter().map(|&i| 100.0 * expl[i].unwrap_or(f64::NAN)).collect(),
            line: Some(("cumulative (%)".into(), rows.iter().map(|&i| 100.0 * cum[i].unwrap_or(f64::NAN)).collect())),
            bar_name: "explained (%)".into(),
            errors: ci.iter().map(|[a, b]| [100.0 * a, 100.0 * b]).collect(),
        };
        imgs.push((g.to_string(), figs.add(&format!("scree-{}-{}", file_stem(column), file_stem(g)), &chart)?));
    }
    writeln!(page, "</table>\n<div class=\"grid\">").unwrap();
    for (g, src) in imgs {
        writeln!(page, "<img src=\"{src}\" alt=\"scree plot, {} {}\">", esc(column), esc(&g)).unwrap();
    }
    writeln!(page, "</div>").unwrap();
    Ok(())
}

/// The reconstruction error per k, pooled and per group, and the k a reader would pick;
/// returns the pooled pick (cross-validated where there is a cross-validation).
fn reconstruction_section(page: &mut String, r: &Table, figs: &mut Figures) -> crate::Result<Option<u32>> {
    let threshold = f64s(r, A::THRESHOLD)?.first().copied().flatten().unwrap_or(f64::NAN);
    let deg = threshold.to_degrees();
    let scopes = curves(r)?;
    writeln!(page, "<p>How many synergies are enough (<code>reconstruction.parquet</code>): each posture rebuilt from the mean and the first k synergies; the RMS joint-angle error over every joint and posture, in sample and cross-validated (the held-out trials or subjects rebuilt from the PCA of the others). The pick is the smallest k whose RMS error is at most {deg:.1}°.</p>").unwrap();
    writeln!(page, "<table>\n<tr><th class=\"l\">postures</th><th class=\"l\">validation</th><th>k picked</th><th>RMS, k = 1 (°)</th><th>k = 2</th><th>k = 3</th></tr>").unwrap();
    let mut pooled_pick = None;
    for (g, cs) in &scopes {
        for (val, curve) in cs {
            let p = pick(curve, threshold);
            if g.is_none() {
                pooled_pick = p.or(pooled_pick);
            }
            let at = |k: u32| curve.iter().find(|c| c.0 == k).map(|c| format!("{:.2}", c.1.to_degrees())).unwrap_or_default();
            let name = g.as_deref().map(esc).unwrap_or_else(|| "pooled".into());
            let k = p.map(|k| k.to_string()).unwrap_or_else(|| "none".into());
            writeln!(page, "<tr><td class=\"l\">{name}</td><td class=\"l\">{}</td><td>{k}</td><td>{}</td><td>{}</td><td>{}</td></tr>", esc(val), at(1), at(2), at(3)).unwrap();
        }
    }
    writeln!(page, "</table>").unwrap();
    let to_series = |name: String, c: &[(u32, f64)]| Series { name, points: c.iter().map(|(k, r)| (f64::from(*k), Some(r.to_degrees()))).collect() };
    let kmax = scopes.iter().flat_map(|(_, cs)| cs.iter().flat_map(|c| c.1.iter().map(|p| p.0))).max().unwrap_or(1);
    let line = Series { name: format!("threshold {deg:.1}°"), points: vec![(1.0, Some(deg)), (f64::from(kmax), Some(deg))] };
    if let Some((_, cs)) = scopes.iter().find(|(g, _)| g.is_none()) {
        let mut series: Vec<Series> = cs.iter().map(|(v, c)| to_series(format!("pooled, {v}"), c)).collect();
        series.push(line.clone());
        let chart = LineChart { title: "reconstruction error, pooled".into(), x_label: "synergies k".into(), y_label: "RMS joint-angle error (°)".into(), series };
        writeln!(page, "<img src=\"{}\" alt=\"reconstruction error, pooled\">", figs.add("reconstruction", &chart)?).unwrap();
    }
    // per group: the cross-validated curve where there is one, else the in-sample one
    let mut series: Vec<Series> = scopes
        .iter()
        .filter_map(|(g, cs)| Some((g.as_ref()?, cs.last()?)))
        .map(|(g, (v, c))| to_series(format!("{g} ({v})"), c))
        .collect();
    if !series.is_empty() {
        series.push(line);
        let chart = LineChart { title: "reconstruction error per group".into(), x_label: "synergies k".into(), y_label: "RMS joint-angle error (°)".into(), series };
        writeln!(page, "<img src=\"{}\" alt=\"reconstruction error per group\">", figs.add("reconstruction-groups", &chart)?).unwrap();
    }
    Ok(pooled_pick)
}

/// How alike the sets of synergies are: the overlap of their first-k subspaces as a heat
/// map, and each set's first synergies matched to the pooled ones.
fn similarity_section(page: &mut String, s: &Table, k_pick: Option<u32>, figs: &mut Figures) -> crate::Result<()> {
    let (a, b, mt) = (strs(s, A::A)?, strs(s, A::B)?, strs(s, A::MATCH)?);
    let (k, cos, overlap, angle) = (u32s(s, A::K)?, f64s(s, A::ABS_COSINE)?, f64s(s, A::OVERLAP)?, f64s(s, A::PRINCIPAL_ANGLE)?);
    let mut sets: Vec<&str> = Vec::new();
    for x in a.iter().chain(&b) {
        if !sets.contains(x) {
            sets.push(x);
        }
    }
    if sets.len() < 2 {
        // one set alone (pooled, without groups or a published matrix): nothing to compare
        return Ok(());
    }
    let kk = k_pick.unwrap_or(3);
    let cell = |x: &str, y: &str| -> Option<f64> {
        if x == y {
            return Some(1.0);
        }
        (0..s.height()).find(|&i| a[i] == x && b[i] == y && k[i] == Some(kk)).and_then(|i| overlap[i])
    };
    let cells: Vec<Vec<Option<f64>>> = sets.iter().map(|x| sets.iter().map(|y| cell(x, y)).collect()).collect();
    writeln!(page, "<p>How alike the synergies are (<code>similarity.parquet</code>): for each pair of sets, the overlap of the subspaces their first k = {kk} synergies span (the mean cos² of the principal angles between them: 1 the same subspace, 0 orthogonal), k being the pooled pick above (cross-validated where there is a cross-validation; 3 where no k reaches the threshold). The table gives each set's first synergies matched to the pooled ones (the pairing that maximises the sum of |cos|) and the largest principal angle of the first-{kk} subspaces.</p>").unwrap();
    // the colour scale from the smallest overlap (rounded down to a tenth) to 1
    let lo = cells.iter().flatten().flatten().fold(1.0f64, |a, &v| a.min(v));
    let range = (((lo * 10.0).floor() / 10.0).min(0.9), 1.0);
    let map = HeatMap { title: format!("subspace overlap of the first {kk} synergies"), names: sets.iter().map(|x| x.to_string()).collect(), cells, range };
    writeln!(page, "<img src=\"{}\" alt=\"similarity heat map\">", figs.add("similarity", &map)?).unwrap();
    writeln!(page, "<table>\n<tr><th class=\"l\">set</th><th>S1 ↔ pooled (|cos|)</th><th>S2 ↔</th><th>S3 ↔</th><th>largest angle, first {kk} (°)</th></tr>").unwrap();
    for x in sets.iter().filter(|x| **x != A::POOLED) {
        let rows: Vec<usize> = (0..s.height()).filter(|&i| a[i] == *x && b[i] == A::POOLED).collect();
        let m = |kth: u32| rows.iter().find(|&&i| k[i] == Some(kth)).map(|&i| match cos[i] {
            Some(c) => format!("{c:.2} ({})", esc(mt[i])),
            None => "—".into(),
        }).unwrap_or_default();
        let ang = rows.iter().find(|&&i| k[i] == Some(kk)).and_then(|&i| angle[i]).map(|t| format!("{:.1}", t.to_degrees())).unwrap_or_default();
        writeln!(page, "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{ang}</td></tr>", esc(x), m(1), m(2), m(3)).unwrap();
    }
    writeln!(page, "</table>").unwrap();
    Ok(())
}
