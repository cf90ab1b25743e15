//! The page's tables for a person: what the data check found (`quality.parquet`) and one row
//! per object's grasp (`grasps.parquet` with `summary.parquet`'s smallest force-closure
//! subset), each grasp with its status; and each grasp drawn with the full synergy set's
//! optimal contact forces (`forces.parquet`).

use std::fmt::Write;

use crate::report::Table;

use super::columns::{quality as Q, sweep as S};
use super::grasps::{GraspRecord, OUTSIDE_LIMITS};
use super::figures::{bad, Figures};
use super::forces::FullSetOptimum;
use super::hand_figures::{arrow_scale, grasp_sticks, ARROW_MM, NORMAL_MM};
use super::names::{html_escape as esc, point_label};
use crate::grasp::Cost;
use crate::hand::Hand;

// Column readers: each value by row, a null as None (or "" and false).
pub(super) fn f64s(df: &Table, c: &str) -> crate::Result<Vec<Option<f64>>> {
    let ca = df.column(c).and_then(|c| c.f64()).map_err(|e| bad(c, e))?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}
pub(super) fn strs<'a>(df: &'a Table, c: &str) -> crate::Result<Vec<&'a str>> {
    let ca = df.column(c).and_then(|c| c.str()).map_err(|e| bad(c, e))?;
    Ok((0..ca.len()).map(|i| ca.get(i).unwrap_or_default()).collect())
}
pub(super) fn u32s(df: &Table, c: &str) -> crate::Result<Vec<Option<u32>>> {
    let ca = df.column(c).and_then(|c| c.u32()).map_err(|e| bad(c, e))?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}
fn u64s(df: &Table, c: &str) -> crate::Result<Vec<Option<u64>>> {
    let ca = df.column(c).and_then(|c| c.u64()).map_err(|e| bad(c, e))?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}

/// The posture rule in words, saying where a rule of time went by sample index (the
/// recordings have no time: `postures.parquet`'s `t_start_s` is null in every trial row).
pub(super) fn rule_in_words(rule: &crate::dataset::PostureRule, postures: &Table) -> crate::Result<String> {
    use crate::dataset::PostureRule;
    let timed = f64s(postures, super::columns::postures::T_START)?.iter().any(Option::is_some);
    Ok(match rule {
        PostureRule::Resample { .. } | PostureRule::TrialMean {} if !timed => {
            format!("{}; the recordings have no time column, so by sample index instead of time", rule.describe())
        }
        _ => rule.describe(),
    })
}

/// The "Data quality" section: counts by severity, errors and warnings in a table, notes
/// folded. Without a quality table (an `import` pipeline reads no recordings): nothing.
pub fn page_quality(page: &mut String, quality: Option<&Table>) -> crate::Result<()> {
    let Some(q) = quality else { return Ok(()) };
    let (sev, kind, joint, count) = (strs(q, Q::SEVERITY)?, strs(q, Q::KIND)?, strs(q, Q::JOINT)?, u64s(q, Q::COUNT)?);
    let (file, line, value, msg) = (strs(q, Q::FILE)?, u64s(q, Q::LINE)?, f64s(q, Q::WORST_VALUE)?, strs(q, Q::MESSAGE)?);
    let (subject, object, trial) = (strs(q, Q::SUBJECT)?, strs(q, Q::OBJECT)?, strs(q, Q::TRIAL)?);
    let n = |s: &str| sev.iter().filter(|x| **x == s).count();
    writeln!(
        page,
        "<h2 id=\"quality\">Data quality</h2>\n<p>What <code>handsyn check</code> finds in the recordings (<code>quality.parquet</code>): {} warning(s), {} note(s). Joint angles are checked in rad against the hand's limits on every sample.</p>",
        n("warning"),
        n("note")
    )
    .unwrap();
    let row = |i: usize| -> String {
        let at = match line[i] {
            Some(l) => {
                let who = if subject[i].is_empty() { String::new() } else { format!("subject {}, ", subject[i]) };
                let what = format!(
                    "{}:{l} ({who}object {}, trial {})",
                    std::path::Path::new(&file[i]).file_name().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default(),
                    object[i],
                    trial[i]
                );
                esc(&what)
            }
            None => String::new(),
        };
        format!(
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{at}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            esc(&sev[i]),
            esc(&kind[i]),
            esc(&joint[i]),
            count[i].map(|c| c.to_string()).unwrap_or_default(),
            value[i].map(|v| format!("{v}")).unwrap_or_default(),
            esc(&msg[i])
        )
    };
    let head = "<table>\n<tr><th class=\"l\">severity</th><th class=\"l\">kind</th><th class=\"l\">joint / channel</th><th>count</th><th class=\"l\">worst at</th><th>value</th><th class=\"l\">what</th></tr>";
    let serious: Vec<usize> = (0..q.height()).filter(|&i| sev[i] != "note").collect();
    if serious.is_empty() {
        writeln!(page, "<p>No warnings.</p>").unwrap();
    } else {
        writeln!(page, "{head}").unwrap();
        for i in serious {
            writeln!(page, "{}", row(i)).unwrap();
        }
        writeln!(page, "</table>").unwrap();
    }
    let notes: Vec<usize> = (0..q.height()).filter(|&i| sev[i] == "note").collect();
    if !notes.is_empty() {
        writeln!(page, "<details><summary>{} note(s)</summary>\n{head}", notes.len()).unwrap();
        for i in notes {
            writeln!(page, "{}", row(i)).unwrap();
        }
        writeln!(page, "</table>\n</details>").unwrap();
    }
    Ok(())
}

/// The "Grasps" section: per object its contacts (limb, model, μ), the counts rank G, c, h,
/// e, p, its status and the smallest force-closure subset (at the sweep's first stiffness
/// point, which is the report order's first row of the object).
pub fn page_grasps(page: &mut String, grasps: &[GraspRecord], stems: &[String], summary: &Table, limits_note: &str) -> crate::Result<()> {
    let (s_object, s_min) = (strs(summary, S::OBJECT)?, u32s(summary, S::MIN_FORCE_CLOSURE_SIZE)?);
    let (s_kss, s_kst) = (f64s(summary, S::K_SS)?, f64s(summary, S::K_STRU)?);
    let first_point = (s_kss.first().copied().flatten(), s_kst.first().copied().flatten());
    let smallest = |o: &str| -> String {
        (0..summary.height())
            .find(|&i| s_object[i] == o && (s_kss[i], s_kst[i]) == first_point)
            .map(|i| match s_min[i] {
                Some(k) => k.to_string(),
                None => "none".into(),
            })
            .unwrap_or_default()
    };
    let point = match first_point {
        (Some(kss), Some(kst)) => format!(" at k_ss = {kss} N·mm/rad, k_stru = {kst} N/mm"),
        _ => String::new(),
    };
    let unusual = grasps.iter().filter(|g| g.status != "ok").count();
    writeln!(
        page,
        "<h2 id=\"grasps\">Grasps</h2>\n<p>One grasp per object, at its mean posture; {unusual} with an unusual status. Smallest force-closure subset: the fewest synergies of a force-closure subset the sweep visited{point}.</p>\n<table>\n<tr><th class=\"l\">object</th><th class=\"l\">contacts (limb model μ)</th><th>rank G</th><th>c</th><th>h</th><th>e</th><th>p</th><th>smallest force-closure subset</th><th class=\"l\">status</th></tr>"
    )
    .unwrap();
    for (g, stem) in grasps.iter().zip(stems) {
        let contacts: Vec<String> = g
            .contacts
            .iter()
            .map(|k| format!("{} {} {}", k.limb, k.model, k.mu))
            .collect();
        let cells: String = g.counts.iter().map(|v| format!("<td>{v}</td>")).collect();
        let st = &g.status;
        let st = if st == "ok" { "ok".to_string() } else { format!("<b>{}</b>", esc(st)) };
        writeln!(
            page,
            "<tr><td class=\"l\"><a href=\"#grasp-{stem}\">{}</a></td><td class=\"l\">{}</td>{cells}<td>{}</td><td class=\"l\">{st}</td></tr>",
            esc(&g.object),
            esc(&contacts.join("; ")),
            smallest(&g.object)
        )
        .unwrap();
    }
    writeln!(page, "</table>").unwrap();
    let outside: Vec<&str> = grasps
        .iter()
        .filter(|g| g.status.contains(OUTSIDE_LIMITS))
        .map(|g| g.object.as_str())
        .collect();
    if !outside.is_empty() {
        let why = if limits_note.is_empty() {
            "The profile gives no reason: check its mapping (signs, offsets, its glove's zero) against the hand's conventions, and the Data quality table above.".to_string()
        } else {
            format!("The profile says: {}.", esc(limits_note))
        };
        writeln!(
            page,
            "<p><b>Outside the hand's limits:</b> {} of {} grasps are built on a mean posture outside the hand's limits ({}): the status says which joint and by how much. The contacts are placed on the posture as the recordings give it, not clamped. {why}</p>",
            outside.len(),
            grasps.len(),
            esc(&outside.join(", "))
        )
        .unwrap();
    }
    Ok(())
}

/// The optimum drawn on a grasp's figure: of Ψ_f where the sweep minimised it (else the first
/// cost it did), at the grasp's own stiffness point where the sweep has it (else its first).
fn drawn_optimum<'a>(g: &GraspRecord, forces: &'a [FullSetOptimum]) -> Option<&'a FullSetOptimum> {
    let mine = || forces.iter().filter(|o| o.object == g.object);
    let (k_stru, k_ss) = match mine().find(|o| o.k_stru == g.k_stru && o.k_ss == g.k_ss) {
        Some(o) => (o.k_stru, o.k_ss),
        None => mine().next().map(|o| (o.k_stru, o.k_ss))?,
    };
    let at_point = || mine().filter(move |o| o.k_stru == k_stru && o.k_ss == k_ss);
    at_point().find(|o| o.cost == Cost::Force).or_else(|| at_point().next())
}

/// Each object's grasp drawn (`plots/grasp-<stem>`), in its own section the Grasps table links
/// to, with the optimal contact forces of the full synergy set as arrows.
pub fn page_grasp_drawings(
    page: &mut String,
    hand: &Hand,
    grasps: &[GraspRecord],
    stems: &[String],
    forces: &[FullSetOptimum],
    figs: &mut Figures,
) -> crate::Result<()> {
    writeln!(page, "<h2 id=\"grasp-drawings\">The grasps drawn</h2>\n<p>Each object's grasp as grasps.parquet holds it: the hand at the object's mean posture, the contacts with their inward normals ({} mm) and the object's centre, in the palm plane and from the side (palm frame, mm). The arrows are the optimal contact forces of the full synergy set (forces.parquet): the force each contact exerts on the object, from its point, for Ψ_f where the sweep minimised it; each figure gives its scale, the largest force at most {} mm long.</p>\n<div class=\"grid\">", NORMAL_MM, ARROW_MM).unwrap();
    for (g, stem) in grasps.iter().zip(stems) {
        let opt = drawn_optimum(g, forces);
        let drawn = opt.and_then(|o| arrow_scale(o.contacts.iter().filter_map(|k| k.force)).map(|s| (o, s)));
        let src = figs.add(&format!("grasp-{stem}"), &grasp_sticks(hand, g, drawn))?;
        let caption = match opt {
            Some(o) => format!(
                "{} = {} at {}: {}",
                o.cost.symbol(),
                o.value.map(|v| format!("{v:.4} {}", if o.cost == Cost::Force { "N" } else { "N·mm" })).unwrap_or_else(|| "—".into()),
                point_label(o.k_ss, o.k_stru),
                o.status
            ),
            None => "no optimal forces in forces.parquet".into(),
        };
        writeln!(
            page,
            "<div id=\"grasp-{stem}\"><h3>{}</h3><img src=\"{src}\" alt=\"the grasp of {}\"><p>{}</p></div>",
            esc(&g.object),
            esc(&g.object),
            esc(&caption)
        )
        .unwrap();
    }
    writeln!(page, "</div>").unwrap();
    Ok(())
}
