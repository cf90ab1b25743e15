//! The page's plots as files: each rendered once as `plots/<stem>.svg` and `.png`; and the
//! report stage's error about its own tables and plots (a bug, not bad input).

use crate::report::plots::{render, Plot};

/// An error of the report stage about a table's column or a plot: the tables are this
/// version's own outputs (the fingerprint says so), so it is a bug, not bad input.
pub(super) fn bad(what: &str, e: impl Into<crate::Cause>) -> crate::Error {
    crate::Error::internal(format!("stage report: {what}"), e)
}

/// A file of the report: its path relative to the reports folder, and its bytes.
pub type ReportFile = (String, Vec<u8>);

/// The plots rendered so far.
pub(super) struct Figures {
    pub(super) files: Vec<ReportFile>,
}

impl Figures {
    /// Renders `plot` as plots/<stem>.svg and .png; returns the SVG's relative path.
    pub(super) fn add(&mut self, stem: &str, plot: &impl Plot) -> crate::Result<String> {
        let rel = format!("plots/{stem}.svg");
        if self.files.iter().any(|(r, _)| *r == rel) {
            return Err(bad(stem, "two plots of this page would share one file name"));
        }
        let (svg, png) = render(plot).map_err(|e| bad(stem, crate::Cause::value(e)))?;
        self.files.push((rel.clone(), svg.into_bytes()));
        self.files.push((format!("plots/{stem}.png"), png));
        Ok(rel)
    }
}

