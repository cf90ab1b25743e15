//! The report page: the reports of a run → plots (SVG and PNG, `plots/`) and one offline page
//! (`index.html`) that shows them and summarises the tables. No science here: every number
//! shown is read from the Parquet reports.

use std::fmt::Write;

use crate::report::Table;

use super::columns::{postures as P, sweep as C, synergies as Y};
use super::page_tables::{f64s, strs, u32s};
use super::names::{html_escape, object_stems, point_label};

use crate::hand::Hand;
use crate::report::plots::{BarChart, Grid, LineChart, Series};
use super::figures::Figures;
use super::subset_digest::SubsetDigest;
pub use super::figures::ReportFile;

/// The tables the page is made from (as read back from the reports folder).
pub struct ReportInputs<'a> {
    pub dataset: &'a str,
    pub description: &'a str,
    pub hand: &'a Hand,
    pub postures: &'a Table,
    pub synergies: &'a Table,
    /// None when the synergies were imported rather than computed by PCA.
    pub variance: Option<&'a Table>,
    pub grasps: &'a Table,
    /// What the page shows of subsets.parquet (read a row group at a time).
    pub subsets: &'a SubsetDigest,
    pub summary: &'a Table,
    /// The full synergy set's optimal contact forces.
    pub forces: &'a Table,
    /// None when no stage checked recordings (an import pipeline reads none).
    pub quality: Option<&'a Table>,
    /// The recordings in words (files, formats, a MAT-file's layout, the calibration).
    pub recordings: String,
    /// The profile's name and file, and the posture rule, as the dataset gives them.
    pub profile: String,
    /// The profile's reason why recordings may leave the hand's limits ("" if it gives none).
    pub limits_note: &'a str,
    pub posture_rule: &'a crate::dataset::PostureRule,
    /// The synergy analysis' tables, those there are.
    pub analysis: super::page_analysis::AnalysisInputs<'a>,
}

/// Marks `<body data-check="ok">` once every image has loaded and nothing was reported as an
/// error, or `"failed"` with the reasons in `data-errors`: what the CI browser check reads.
const LOAD_CHECK: &str = include_str!("../../assets/load-check.html");

/// The synergy matrix and variances as the page shows them.
struct SynergyData {
    joints: Vec<String>,
    /// S1…Sk, the columns present.
    syn_cols: Vec<String>,
    mean: Vec<f64>,
    s_cols: Vec<Vec<f64>>,
    /// Empty when the synergies were imported (no PCA variances).
    explained: Vec<f64>,
    cumulative: Vec<f64>,
    std_rad: Option<Vec<f64>>,
    /// The bootstrap interval of each component's fraction explained (empty without one).
    explained_ci: Vec<[f64; 2]>,
}

fn read_synergy_data(r: &ReportInputs) -> crate::Result<SynergyData> {
    let joints = r.hand.joint_names_owned();
    let syn_cols: Vec<String> = (1..=joints.len())
        .map(|k| format!("S{k}"))
        .take_while(|c| r.synergies.column(c).is_ok())
        .collect();
    let mean: Vec<f64> = f64s(r.synergies, Y::MEAN)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect();
    let mut s_cols: Vec<Vec<f64>> = Vec::new();
    for c in &syn_cols {
        s_cols.push(
            f64s(r.synergies, c)?
                .into_iter()
                .map(|v| v.unwrap_or(f64::NAN))
                .collect(),
        );
    }
    let (explained, cumulative, std_rad) = match r.variance {
        Some(v) => (
            f64s(v, Y::EXPLAINED)?
                .into_iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect::<Vec<_>>(),
            f64s(v, Y::CUMULATIVE)?
                .into_iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect::<Vec<_>>(),
            Some(
                f64s(v, Y::STD)?
                    .into_iter()
                    .map(|x| x.unwrap_or(f64::NAN))
                    .collect::<Vec<_>>(),
            ),
        ),
        None => (vec![], vec![], None),
    };
    Ok(SynergyData {
        joints,
        syn_cols,
        mean,
        s_cols,
        explained,
        cumulative,
        std_rad,
        explained_ci: super::page_analysis::explained_intervals(r.analysis.bootstrap, None)?,
    })
}

/// The report's files: every plot (SVG + PNG) and `index.html`, in a fixed order.
pub fn report_files(r: &ReportInputs) -> crate::Result<Vec<ReportFile>> {
    let mut figs = Figures::new()?;
    let mut page = String::new();
    let level = strs(r.postures, P::LEVEL)?;
    let trials = level.iter().filter(|l| **l == "trial").count();
    let objects: Vec<String> = strs(r.postures, P::OBJECT)?
        .into_iter()
        .zip(&level)
        .filter(|(_, l)| **l == "object")
        .map(|(o, _)| o.to_string())
        .collect();
    let syn = read_synergy_data(r)?;
    let mut synergy_figs = synergy_figures(r, &syn, &mut figs)?;
    synergy_figs.extend(hand_figures(r, &syn, &mut figs)?);
    let rows = r.subsets;
    let cost_figs = cost_figures(&objects, rows, &mut figs)?;
    let fcf = fc_figures(r, &objects, &syn.syn_cols, rows, &mut figs)?;
    page_head(&mut page, r, trials, objects.len(), &syn)?;
    super::page_tables::page_quality(&mut page, r.quality)?;
    let grasps = super::grasps::read_grasps(r.grasps, &r.hand.joint_names_owned())
        .map_err(|e| super::figures::bad("grasps.parquet", e))?;
    let grasp_stems = object_stems(&grasps.iter().map(|g| g.object.clone()).collect::<Vec<_>>());
    super::page_tables::page_grasps(&mut page, &grasps, &grasp_stems, r.summary, r.limits_note)?;
    let forces = super::forces::read_forces(r.forces).map_err(|e| super::figures::bad("forces.parquet", e))?;
    super::page_tables::page_grasp_drawings(&mut page, r.hand, &grasps, &grasp_stems, &forces, &mut figs)?;
    page_synergies(&mut page, &syn, &synergy_figs);
    super::page_analysis::page_analysis(&mut page, &r.analysis, &mut figs)?;
    page_force_closure(&mut page, &syn.syn_cols, rows, &fcf);
    page_costs(&mut page, &cost_figs);
    page_solves(&mut page, rows);
    let n_grasps = grasps.len();
    writeln!(page, "<p>Grasps analysed: {n_grasps}. Every number on this page is read from the Parquet reports beside it (columns in reports/README.md).</p>\n</body>\n</html>").unwrap();

    let mut files = figs.finish()?;
    files.push(("index.html".into(), page.into_bytes()));
    Ok(files)
}

/// The scree plot and the first synergies as bars.
fn synergy_figures(
    r: &ReportInputs,
    syn: &SynergyData,
    figs: &mut Figures,
) -> crate::Result<Vec<(&'static str, String)>> {
    let SynergyData { joints, syn_cols, s_cols, explained, cumulative, .. } = syn;
    let mut synergy_figs = Vec::new();
    if !explained.is_empty() {
        let scree = BarChart {
            title: if syn.explained_ci.is_empty() {
                format!("{}: variance explained per synergy", r.dataset)
            } else {
                format!("{}: variance explained per synergy (bars: bootstrap interval)", r.dataset)
            },
            x_label: "synergy".into(),
            y_label: "variance explained (%)".into(),
            categories: syn_cols.clone(),
            values: explained.iter().map(|v| 100.0 * v).collect(),
            line: Some((
                "cumulative (%)".into(),
                cumulative.iter().map(|v| 100.0 * v).collect(),
            )),
            bar_name: "explained (%)".into(),
            errors: syn.explained_ci.iter().map(|[a, b]| [100.0 * a, 100.0 * b]).collect(),
        };
        synergy_figs.push(("scree plot", figs.add("scree", &scree)?));
    }
    for (k, col) in s_cols.iter().enumerate().take(3) {
        let share = explained
            .get(k)
            .map(|v| format!(" ({:.1} % of variance)", 100.0 * v))
            .unwrap_or_default();
        let errors = super::page_analysis::loading_intervals(r.analysis.bootstrap, &syn_cols[k], joints)?;
        let bars = BarChart {
            title: format!("synergy {}{share}{}", syn_cols[k], if errors.is_empty() { "" } else { ", bars: bootstrap interval" }),
            x_label: "joint".into(),
            y_label: "component (rad per unit amplitude)".into(),
            categories: joints.clone(),
            values: col.clone(),
            line: None,
            bar_name: syn_cols[k].clone(),
            errors,
        };
        synergy_figs.push((
            "synergy as joint angles",
            figs.add(&format!("synergy-{}", syn_cols[k]), &bars)?,
        ));
    }
    Ok(synergy_figs)
}

/// The hand at the mean posture and at mean ± σ_k along each of the first two synergies.
fn hand_figures(
    r: &ReportInputs,
    syn: &SynergyData,
    figs: &mut Figures,
) -> crate::Result<Vec<(&'static str, String)>> {
    let SynergyData { syn_cols, mean, s_cols, std_rad, .. } = syn;
    let mut synergy_figs = Vec::new();
    for (k, col) in s_cols.iter().enumerate().take(2) {
        let (amp, amp_label) = match &std_rad {
            Some(sd) => (sd[k], format!("σ = {:.3} rad", sd[k])),
            None => (0.5, "amplitude 0.5 rad (no PCA variance)".to_string()),
        };
        let postures: Vec<(String, Vec<f64>)> =
            [(-1.0, "mean − σ"), (0.0, "mean"), (1.0, "mean + σ")]
                .iter()
                .map(|(sign, name)| {
                    (
                        name.to_string(),
                        mean.iter()
                            .zip(col)
                            .map(|(m, s)| m + sign * amp * s)
                            .collect(),
                    )
                })
                .collect();
        let sticks = super::hand_figures::hand_sticks(
            r.hand,
            format!("the hand along {} ({amp_label})", syn_cols[k]),
            postures,
        );
        synergy_figs.push((
            "hand postures",
            figs.add(&format!("hand-{}", syn_cols[k]), &sticks)?,
        ));
    }

    Ok(synergy_figs)
}

/// Ψ_f and Ψ_η against the number of synergies (nested-forward), one curve per stiffness
/// point: (object, Ψ_f plot, Ψ_η plot).
fn cost_figures(
    objects: &[String],
    rows: &SubsetDigest,
    figs: &mut Figures,
) -> crate::Result<Vec<(String, String, String)>> {
    let super::subset_digest::Drawn { kss, kst, size, fwd, psi_f, psi_eta, .. } = &rows.drawn;
    let points = &rows.points;
    let rows_of = |o: &str| rows.rows_of(o);
    let mut cost_figs: Vec<(String, String, String)> = Vec::new();
    for (o, stem) in objects.iter().zip(object_stems(objects)) {
        let mut charts = Vec::new();
        for (cost, values, unit) in [("Ψ_f", &psi_f, "N"), ("Ψ_η", &psi_eta, "N·mm")] {
            let series: Vec<Series> = points
                .iter()
                .map(|&(a, b)| Series {
                    name: point_label(a, b),
                    points: rows_of(o)
                        .filter(|&i| fwd[i] && kss[i] == a && kst[i] == b)
                        .map(|i| (size[i].unwrap_or(0) as f64, values[i]))
                        .collect(),
                })
                .filter(|s| !s.points.is_empty())
                .collect();
            if series.is_empty() {
                continue;
            }
            let chart = LineChart {
                title: format!("{o}: optimal {cost}, nested-forward subsets"),
                x_label: "number of synergies s (S1…Ss)".into(),
                y_label: format!("optimal {cost} ({unit})"),
                series,
            };
            let stem = format!(
                "{}-{stem}",
                if cost == "Ψ_f" { "psi_f" } else { "psi_eta" },
            );
            charts.push(figs.add(&stem, &chart)?);
        }
        if charts.len() == 2 {
            cost_figs.push((o.clone(), charts[0].clone(), charts[1].clone()));
        }
    }

    Ok(cost_figs)
}

/// The force-closure figures of the first stiffness point and the smallest force-closure
/// size per (object, stiffness point).
struct FcFigures {
    fc_map: Option<String>,
    min_fc_hist: Option<String>,
    /// (object, k_ss, k_stru, smallest force-closure size).
    min_fc_of: Vec<(String, f64, f64, Option<u32>)>,
}

/// The map of force closure per object and single synergy, and the histogram of the
/// smallest force-closure subset size, at the first stiffness point.
fn fc_figures(
    r: &ReportInputs,
    objects: &[String],
    syn_cols: &[String],
    rows: &SubsetDigest,
    figs: &mut Figures,
) -> crate::Result<FcFigures> {
    let super::subset_digest::Drawn { kss, kst, single, fc, name, .. } = &rows.drawn;
    let points = &rows.points;
    let rows_of = |o: &str| rows.rows_of(o);
    let first_point = points.first().copied();
    let mut fc_map = None;
    let mut min_fc_hist = None;
    let min_size = u32s(r.summary, C::MIN_FORCE_CLOSURE_SIZE)?;
    let sum_obj = strs(r.summary, C::OBJECT)?;
    let sum_kss = f64s(r.summary, C::K_SS)?;
    let sum_kst = f64s(r.summary, C::K_STRU)?;
    let mut min_fc_of: Vec<(String, f64, f64, Option<u32>)> = Vec::new();
    for i in 0..sum_obj.len() {
        let key = (
            sum_obj[i].to_string(),
            sum_kss[i].unwrap_or(f64::NAN),
            sum_kst[i].unwrap_or(f64::NAN),
        );
        if !min_fc_of
            .iter()
            .any(|m| (m.0.as_str(), m.1, m.2) == (key.0.as_str(), key.1, key.2))
        {
            min_fc_of.push((key.0, key.1, key.2, min_size[i]));
        }
    }
    if let Some((a, b)) = first_point {
        let cells: Vec<Vec<Option<bool>>> = objects
            .iter()
            .map(|o| {
                syn_cols
                    .iter()
                    .enumerate()
                    .map(|(k, _)| {
                        rows_of(o)
                            .find(|&i| {
                                single[i] && kss[i] == a && kst[i] == b && name[i] == syn_cols[k]
                            })
                            .map(|i| fc[i])
                    })
                    .collect()
            })
            .collect();
        if cells.iter().flatten().any(Option::is_some) {
            let grid = Grid {
                title: format!("force closure with one synergy ({})", point_label(a, b)),
                x_label: "synergy".into(),
                y_label: "object".into(),
                rows: objects.to_vec(),
                cols: syn_cols.to_vec(),
                cells,
                yes: "force-closure".into(),
                no: "not force-closure".into(),
            };
            fc_map = Some(figs.add("fc-map", &grid)?);
        }
        let n = syn_cols.len();
        let mut counts = vec![0.0; n + 1];
        for m in min_fc_of.iter().filter(|m| m.1 == a && m.2 == b) {
            match m.3 {
                Some(k) if (1..=n as u32).contains(&k) => counts[k as usize - 1] += 1.0,
                _ => counts[n] += 1.0,
            }
        }
        let mut cats: Vec<String> = (1..=n).map(|k| k.to_string()).collect();
        cats.push("none".into());
        let hist = BarChart {
            title: format!("smallest force-closure subset size ({})", point_label(a, b)),
            x_label: "smallest number of synergies giving force closure".into(),
            y_label: "objects".into(),
            categories: cats,
            values: counts,
            line: None,
            bar_name: "objects".into(),
            errors: Vec::new(),
        };
        min_fc_hist = Some(figs.add("min-fc-size", &hist)?);
    }

    Ok(FcFigures {
        fc_map,
        min_fc_hist,
        min_fc_of,
    })
}

/// The page's head, its data table.
fn page_head(page: &mut String, r: &ReportInputs, trials: usize, n_objects: usize, syn: &SynergyData) -> crate::Result<()> {
    let (joints, syn_cols) = (&syn.joints, &syn.syn_cols);
    let esc = html_escape;
    write!(
        page,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>handsyn: {ds}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }}\ntable {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}\ntd, th {{ border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }}\nth {{ background: #eee; }}\ntd.l, th.l {{ text-align: left; }}\nimg {{ max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }}\n.grid {{ display: grid; grid-template-columns: 1fr 1fr; gap: 0.5em; }}\n</style>\n{CHECK}</head>\n<body>\n<h1>handsyn report: {ds}</h1>\n<p>{desc}</p>\n",
        ds = esc(r.dataset),
        desc = esc(r.description),
        CHECK = LOAD_CHECK
    )
    .unwrap();
    // the postures that entered PCA (variance.parquet says how many): one per trial, or every
    // sample; none when the synergies were imported
    let pca_rows = match r.variance {
        None => "none (imported synergies)".to_string(),
        Some(v) => {
            let n = v.column(Y::N_POSTURES).and_then(|c| c.u64()).ok().and_then(|c| c.get(0));
            let how = match r.posture_rule {
                crate::dataset::PostureRule::EverySample {} => "every sample".to_string(),
                crate::dataset::PostureRule::Resample { samples } => format!("{samples} per trial, resampled"),
                _ => "one per trial".to_string(),
            };
            n.map(|n| format!("{n} ({how})")).unwrap_or_default()
        }
    };
    let row = |k: &str, v: String| format!("<tr><th class=\"l\">{k}</th><td class=\"l\">{}</td></tr>", esc(&v));
    writeln!(
        page,
        "<h2>Data</h2>\n<table>\n{}\n{}\n{}\n{}\n{}\n{}\n{}\n{}\n</table>",
        row("recordings", r.recordings.clone()),
        row("profile", r.profile.clone()),
        row("posture rule", super::page_tables::rule_in_words(r.posture_rule, r.postures)?),
        row("trials", trials.to_string()),
        row("postures in PCA", pca_rows),
        row("objects", n_objects.to_string()),
        row("joints", joints.len().to_string()),
        row("synergies", syn_cols.len().to_string())
    )
    .unwrap();
    Ok(())
}

/// The synergies section: variances and the synergy figures.
fn page_synergies(page: &mut String, syn: &SynergyData, synergy_figs: &[(&str, String)]) {
    let SynergyData { syn_cols, explained, cumulative, .. } = syn;
    writeln!(page, "<h2>Synergies</h2>").unwrap();
    if explained.is_empty() {
        writeln!(
            page,
            "<p>Synergies imported from a file (no PCA variances).</p>"
        )
        .unwrap();
    } else {
        writeln!(page, "<table>\n<tr><th class=\"l\">synergy</th><th>explained (%)</th><th>cumulative (%)</th></tr>").unwrap();
        for k in 0..explained.len().min(5) {
            writeln!(
                page,
                "<tr><td class=\"l\">{}</td><td>{:.1}</td><td>{:.1}</td></tr>",
                syn_cols[k],
                100.0 * explained[k],
                100.0 * cumulative[k]
            )
            .unwrap();
        }
        writeln!(page, "</table>").unwrap();
    }
    for (alt, src) in synergy_figs {
        writeln!(page, "<img src=\"{src}\" alt=\"{alt}\">").unwrap();
    }

}

/// The force-closure section: counts per stiffness point and the figures.
fn page_force_closure(page: &mut String, syn_cols: &[String], rows: &SubsetDigest, fcf: &FcFigures) {
    let esc = html_escape;
    let points = &rows.points;
    let FcFigures { fc_map, min_fc_hist, min_fc_of } = fcf;
    writeln!(page, "<h2>Force closure</h2>").unwrap();
    writeln!(page, "<p>Objects whose smallest force-closure subset has at most s synergies (so that some subset of s synergies is force-closure), per stiffness point.</p>").unwrap();
    write!(page, "<table>\n<tr><th class=\"l\">stiffness point</th>").unwrap();
    for s in 1..=syn_cols.len() {
        write!(page, "<th>s ≤ {s}</th>").unwrap();
    }
    writeln!(page, "<th>never</th></tr>").unwrap();
    for &(a, b) in points {
        write!(page, "<tr><td class=\"l\">{}</td>", esc(&point_label(a, b))).unwrap();
        let here: Vec<Option<u32>> = min_fc_of
            .iter()
            .filter(|m| m.1 == a && m.2 == b)
            .map(|m| m.3)
            .collect();
        for s in 1..=syn_cols.len() as u32 {
            write!(
                page,
                "<td>{}</td>",
                here.iter().filter(|m| m.is_some_and(|k| k <= s)).count()
            )
            .unwrap();
        }
        writeln!(
            page,
            "<td>{}</td></tr>",
            here.iter().filter(|m| m.is_none()).count()
        )
        .unwrap();
    }
    writeln!(page, "</table>").unwrap();
    for (alt, src) in [
        ("force-closure map", fc_map),
        ("smallest force-closure size", min_fc_hist),
    ] {
        if let Some(src) = src {
            writeln!(page, "<img src=\"{src}\" alt=\"{alt}\">").unwrap();
        }
    }

}

/// The optimal-forces section: the cost plots per object.
fn page_costs(page: &mut String, cost_figs: &[(String, String, String)]) {
    let esc = html_escape;
    writeln!(page, "<h2>Optimal forces per object</h2>\n<p>Ψ_f = ‖f‖ and Ψ_η = ‖Sᵀ Jᵀ f‖ along the nested-forward subsets S1…Ss; a gap is an infeasible subset (not force-closure).</p>\n<div class=\"grid\">").unwrap();
    for (o, a, b) in cost_figs {
        writeln!(
            page,
            "<img src=\"{a}\" alt=\"{} Ψ_f\">\n<img src=\"{b}\" alt=\"{} Ψ_η\">",
            esc(o),
            esc(o)
        )
        .unwrap();
    }
    writeln!(page, "</div>").unwrap();

}

/// The solves section: rows with a solve that did not end cleanly, and the slowest subsets.
fn page_solves(page: &mut String, rows: &SubsetDigest) {
    let esc = html_escape;
    writeln!(page, "<h2>Solves</h2>").unwrap();
    let listed: Vec<String> = rows.by_status.iter().map(|(s, c)| format!("{} {c}", esc(s))).collect();
    writeln!(page, "<p>Solves by status (force closure and each cost): {}.</p>", listed.join(", ")).unwrap();
    writeln!(
        page,
        "<p>{} of {} subset rows have a solve that ended other than optimal or infeasible.</p>",
        rows.failed_rows, rows.total
    )
    .unwrap();
    if !rows.failed.is_empty() {
        writeln!(page, "<table>\n<tr><th class=\"l\">object</th><th class=\"l\">stiffness point</th><th class=\"l\">subset</th><th class=\"l\">problem</th><th class=\"l\">status</th></tr>").unwrap();
        for (row, what, st) in &rows.failed {
            writeln!(page, "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{what}</td><td class=\"l\">{}</td></tr>", esc(&row.obj), esc(&point_label(row.kss, row.kst)), &row.name, esc(st)).unwrap();
        }
        writeln!(page, "</table>").unwrap();
    }
    writeln!(page, "<p>The slowest subsets (interior-point iterations of their own solves: force closure and the costs):</p>\n<table>\n<tr><th class=\"l\">object</th><th class=\"l\">stiffness point</th><th class=\"l\">subset</th><th>iterations</th></tr>").unwrap();
    for (n, _, row) in &rows.slowest {
        writeln!(page, "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td></tr>", esc(&row.obj), esc(&point_label(row.kss, row.kst)), &row.name, n).unwrap();
    }
    writeln!(page, "</table>").unwrap();
}
