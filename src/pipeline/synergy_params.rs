//! The parameters of the stages that make and study synergies: ingest's posture rule (in place
//! of the dataset's), PCA's grouping, and the synergy analysis (reconstruction error,
//! similarity, bootstrap), as a pipeline file writes them and as checked.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::at::At;
use crate::dataset::PostureRule;
use crate::error::Result;
use crate::paths::join_normalized;

/// A `[[stage]]` entry named `ingest`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct IngestEntry {
    #[serde(default)]
    pub(super) outputs: BTreeMap<String, String>,
    /// A posture rule for this pipeline in place of the dataset's `[posture]`.
    posture: Option<PostureRule>,
}

/// A `[[stage]]` entry named `pca`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PcaEntry {
    #[serde(default)]
    pub(super) outputs: BTreeMap<String, String>,
    group_by: Option<String>,
}

/// A `[[stage]]` entry named `synergy-analysis`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AnalysisEntry {
    #[serde(default)]
    pub(super) outputs: BTreeMap<String, String>,
    threshold_deg: Option<f64>,
    cross_validation: Option<CrossValidation>,
    // signed, so that a negative count is our message at its field, not serde's
    bootstrap: Option<i64>,
    confidence: Option<f64>,
    seed: Option<i64>,
    compare: Option<PathBuf>,
}


/// Parameters of the `pca` stage.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PcaParams {
    /// Synergies per value of this recordings column too (`subject`, `object` or one of the
    /// dataset's `columns.groups`), next to the pooled ones.
    pub group_by: Option<String>,
}

/// Which postures a cross-validation fold holds out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrossValidation {
    /// Leave one subject out where a set of postures has two subjects or more, else one trial.
    #[default]
    Auto,
    LeaveOneTrialOut,
    LeaveOneSubjectOut,
    /// In-sample errors only.
    None,
}

impl CrossValidation {
    pub fn as_str(self) -> &'static str {
        match self {
            CrossValidation::Auto => "auto",
            CrossValidation::LeaveOneTrialOut => "leave-one-trial-out",
            CrossValidation::LeaveOneSubjectOut => "leave-one-subject-out",
            CrossValidation::None => "none",
        }
    }
}

/// Parameters of the `synergy-analysis` stage.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisParams {
    /// The RMS reconstruction error a reader accepts, degrees (the page's pick of k).
    pub threshold_deg: f64,
    pub cross_validation: CrossValidation,
    /// Bootstrap resamples (0: no bootstrap).
    pub bootstrap: usize,
    /// Confidence level of the bootstrap intervals, in (0, 1).
    pub confidence: f64,
    pub seed: u64,
    /// A folder with a published `synergies.csv` to compare the dataset's synergies with.
    pub compare: Option<PathBuf>,
}

/// Default RMS error threshold, degrees: the usual resolution of a data glove.
pub const DEFAULT_THRESHOLD_DEG: f64 = 5.0;
/// Default bootstrap resamples.
pub const DEFAULT_BOOTSTRAP: usize = 1000;
/// Most bootstrap resamples a pipeline may ask for.
pub const MAX_BOOTSTRAP: i64 = 1_000_000;

/// Ingest's posture rule, checked, with its fingerprint entry.
pub(super) fn ingest_params(at: &At, e: &IngestEntry, params: &mut BTreeMap<String, String>) -> Result<Option<PostureRule>> {
    if let Some(rule) = e.posture {
        rule.check(at.path, &at.field("posture"))?;
        params.insert("posture".into(), format!("{rule:?}"));
    }
    Ok(e.posture)
}

/// PCA's grouping, checked, with its fingerprint entry.
pub(super) fn pca_params(at: &At, e: &PcaEntry, params: &mut BTreeMap<String, String>) -> Result<PcaParams> {
    if let Some(g) = &e.group_by {
        if g.is_empty() || g == "trial" {
            return Err(at.err("group_by", format!("cannot group by `{g}`: PCA groups by `subject`, `object` or a column of the dataset's `columns.groups`")));
        }
        params.insert("group_by".into(), g.clone());
    }
    Ok(PcaParams { group_by: e.group_by.clone() })
}

/// The analysis' parameters, each checked, with their fingerprint entries.
pub(super) fn analysis_params(at: &At, e: &AnalysisEntry, dir: &Path, params: &mut BTreeMap<String, String>) -> Result<AnalysisParams> {
    let threshold_deg = e.threshold_deg.unwrap_or(DEFAULT_THRESHOLD_DEG);
    if !(threshold_deg > 0.0 && threshold_deg <= 90.0) {
        return Err(at.err("threshold_deg", format!("{threshold_deg} is out of range (0, 90] degrees")));
    }
    let bootstrap = match e.bootstrap {
        None => DEFAULT_BOOTSTRAP,
        Some(b) if (0..=MAX_BOOTSTRAP).contains(&b) => b as usize,
        Some(b) => return Err(at.err("bootstrap", format!("{b} is not a number of resamples in [0, {MAX_BOOTSTRAP}]"))),
    };
    let confidence = e.confidence.unwrap_or(0.95);
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(at.err("confidence", format!("{confidence} is not a confidence level in (0, 1)")));
    }
    let seed = match e.seed {
        None => 1,
        Some(s) if s >= 0 => s as u64,
        Some(s) => return Err(at.err("seed", format!("{s} is negative: a seed is a whole number ≥ 0"))),
    };
    let p = AnalysisParams {
        threshold_deg,
        cross_validation: e.cross_validation.unwrap_or_default(),
        bootstrap,
        confidence,
        seed,
        compare: e.compare.as_ref().map(|c| join_normalized(dir, c)),
    };
    params.insert("threshold_deg".into(), format!("{threshold_deg:?}"));
    params.insert("cross_validation".into(), p.cross_validation.as_str().into());
    params.insert("bootstrap".into(), bootstrap.to_string());
    params.insert("confidence".into(), format!("{confidence:?}"));
    params.insert("seed".into(), seed.to_string());
    Ok(p)
}
