//! `quality.parquet`: what `handsyn check` finds in the data, written by the ingest stage so
//! that it stays with the reports (and on the page) after the console has scrolled past.

use crate::report::{Column, Table};

use super::columns::quality as C;
use crate::dataset::CheckReport;

/// One row per finding, in check's order (errors, warnings, notes). Columns documented in
/// `reports/README.md`.
pub fn quality_table(report: &CheckReport) -> Table {
    let f = &report.findings;
    let worst = |get: &dyn Fn(&crate::dataset::Location) -> Option<String>| -> Vec<Option<String>> {
        f.iter().map(|x| x.worst.as_ref().and_then(get)).collect()
    };
    let cols = vec![
        Column::new("stage", vec!["ingest"; f.len()]),
        Column::new(C::SEVERITY, f.iter().map(|x| x.severity.as_str()).collect::<Vec<_>>()),
        Column::new(C::KIND, f.iter().map(|x| x.kind).collect::<Vec<_>>()),
        Column::new(C::JOINT, f.iter().map(|x| x.subject.clone()).collect::<Vec<_>>()),
        Column::new(C::COUNT, f.iter().map(|x| x.count).collect::<Vec<_>>()),
        Column::new(C::SUBJECT, worst(&|w| w.subject.clone())),
        Column::new(C::OBJECT, worst(&|w| Some(w.object.clone()))),
        Column::new(C::TRIAL, worst(&|w| Some(w.trial.clone()))),
        Column::new(C::WORST_VALUE, f.iter().map(|x| x.worst.as_ref().map(|w| w.value).filter(|v| v.is_finite())).collect::<Vec<_>>()),
        Column::new(C::FILE, worst(&|w| Some(w.path.display().to_string()))),
        Column::new(C::LINE, f.iter().map(|x| x.worst.as_ref().map(|w| w.line)).collect::<Vec<_>>()),
        Column::new(C::MESSAGE, f.iter().map(|x| x.message.clone()).collect::<Vec<_>>()),
    ];
    Table::new(f.len(), cols)
}

/// "data check on record: 14 warning(s), 7 note(s) in quality.parquet" for a quality table
/// with warnings or notes; None for a clean one, or one that cannot be read (the next run
/// rebuilds it).
pub fn on_record(path: &std::path::Path) -> Option<String> {
    let df = crate::report::read_parquet(path).ok()?;
    let sev = df.column(C::SEVERITY).ok()?.str().ok()?.clone();
    let count = |s: &str| (0..sev.len()).filter(|&i| sev.get(i) == Some(s)).count();
    let (w, n) = (count("warning"), count("note"));
    (w + n > 0).then(|| {
        format!(
            "data check on record: {w} warning(s), {n} note(s) in {}",
            path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
        )
    })
}
