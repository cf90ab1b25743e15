//! Stage `report`: every report table read back → the plots and `index.html` (built by
//! [`super::page`]), the page where the pipeline puts it and the plots beside it.

use std::path::Path;

use super::page::{report_files, ReportInputs};
use super::subset_digest::read_subset_digest;
use super::stage::{Computed, Stage, StageIo};
use crate::error::Result;
use crate::report::{read_parquet, Output};

/// Stage `report`.
pub struct ReportStage;

impl Stage for ReportStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let read = |key: &str| read_parquet(&io.input(key)?);
        // variance only when a PCA wrote it (an import does not)
        let variance = match (io.input)("variance") {
            Some(p) => Some(read_parquet(&p)?),
            None => None,
        };
        // the data check's findings when an ingest wrote them
        let quality = match (io.input)("quality") {
            Some(p) => Some(read_parquet(&p)?),
            None => None,
        };
        // the synergy analysis' tables, those its stages wrote (pca writes the by-group ones
        // only when it groups)
        let optional = |key: &str| -> Result<Option<crate::report::Table>> {
            match (io.input)(key).filter(|p| p.exists()) {
                Some(p) => Ok(Some(read_parquet(&p)?)),
                None => Ok(None),
            }
        };
        let (variance_by_group, reconstruction, similarity, bootstrap) =
            (optional("variance_by_group")?, optional("reconstruction")?, optional("similarity")?, optional("bootstrap")?);
        let (postures, synergies, grasps, subsets, summary, forces) = (
            read("postures")?,
            read("synergies")?,
            read("grasps")?,
            read_subset_digest(&io.input("subsets")?)?,
            read("summary")?,
            read("forces")?,
        );
        let files = report_files(&ReportInputs {
            dataset: &ds.name,
            description: &ds.description,
            hand: &ds.hand,
            postures: &postures,
            synergies: &synergies,
            variance: variance.as_ref(),
            grasps: &grasps,
            subsets: &subsets,
            summary: &summary,
            forces: &forces,
            quality: quality.as_ref(),
            recordings: ds.recordings_in_words(),
            profile: format!(
                "{} ({}{})",
                ds.profile.name,
                ds.profile.path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
                match ds.profile.zero {
                    crate::dataset::GloveZero::FlatHand => "; the glove's zero is the flat hand",
                    crate::dataset::GloveZero::Model => "",
                }
            ),
            limits_note: &ds.profile.limits_note,
            posture_rule: &ds.posture,
            analysis: super::page_analysis::AnalysisInputs {
                variance_by_group: variance_by_group.as_ref(),
                reconstruction: reconstruction.as_ref(),
                similarity: similarity.as_ref(),
                bootstrap: bootstrap.as_ref(),
            },
        })?;
        let index_rel = io.config.outputs["index"].clone();
        let base = index_rel.parent().map(Path::to_path_buf).unwrap_or_default();
        let notes = vec![format!(
            "{} plots (SVG + PNG) and {}",
            (files.len() - 1) / 2,
            index_rel.display()
        )];
        let outputs = files
            .into_iter()
            .map(|(rel, bytes)| {
                // the page goes where the pipeline says; plots beside it, as it links them
                let rel_path = if rel == "index.html" {
                    index_rel.clone()
                } else {
                    base.join(&rel)
                };
                (
                    rel_path.display().to_string(),
                    Output::file(io.dir.join(&rel_path), bytes),
                )
            })
            .collect();
        Ok(Computed::new(outputs, notes))
    }
}
