//! Stage `synergy-analysis`: the postures PCA took → how many synergies are enough
//! (`reconstruction.parquet`), how alike the groups' synergies are and how like a published
//! matrix (`similarity.parquet`), how stable they are under resampling of trials
//! (`bootstrap.parquet`). The pooled and per-group PCAs are recomputed from the postures by the
//! PCA stage's own functions, so they are bit for bit the ones `pca` wrote.

use crate::report::{Column, Strings, Table};

use super::columns::analysis as A;
use super::columns::synergies as Y;
use super::ingest::{read_postures, PostureSet};
use super::pca::{group_pcas, groups_of};
use super::stage::{Computed, Stage, StageIo};
use crate::error::{Error, Result};
use crate::pipeline::{AnalysisParams, CrossValidation, StageParams, COMPARE_FILE};
use crate::synergy::{self, Pca, ReconstructionError, Scatter};

/// A set of postures the analysis studies: all of them (pooled) or one group's.
pub struct Scope {
    /// `None`: pooled; else the group's value of the grouping column.
    pub group: Option<String>,
    /// Its name in `similarity.parquet` and the notes: `pooled` or `<column>=<value>`.
    pub name: String,
    /// Trial indices into the posture set.
    pub trials: Vec<usize>,
    pub pca: Pca,
}

/// The grouping column `pca` used, from `synergies_by_group.parquet`, if it grouped.
fn grouping(io: &StageIo) -> Result<Option<String>> {
    let Some(path) = (io.input)("synergies_by_group").filter(|p| p.exists()) else { return Ok(None) };
    let t = crate::report::read_parquet(&path)?;
    let col = t.column(Y::GROUP_BY).and_then(|c| c.str()).map_err(|e| Error::parquet(&path, e))?;
    Ok(col.get(0).map(str::to_string))
}

/// Each trial's PCA postures (row-major), in trial order.
fn trial_rows(set: &PostureSet, n: usize) -> Vec<Vec<f64>> {
    let mut rows = vec![Vec::new(); set.trials.len()];
    for (row, &t) in set.pca_postures.chunks_exact(n).zip(&set.pca_trial) {
        rows[t as usize].extend_from_slice(row);
    }
    rows
}

/// The folds of a scope's cross-validation and the rule they follow (None: no folds).
fn folds(set: &PostureSet, trials: &[usize], asked: CrossValidation) -> Option<(&'static str, Vec<Vec<usize>>)> {
    let mut subjects: Vec<(Option<&str>, Vec<usize>)> = Vec::new();
    for &t in trials {
        let s = set.trials[t].subject.as_deref();
        match subjects.iter_mut().find(|(v, _)| *v == s) {
            Some((_, ts)) => ts.push(t),
            None => subjects.push((s, vec![t])),
        }
    }
    let by_subject = match asked {
        CrossValidation::None => return None,
        CrossValidation::LeaveOneTrialOut => false,
        CrossValidation::Auto | CrossValidation::LeaveOneSubjectOut => subjects.len() >= 2,
    };
    Some(if by_subject {
        (A::LOSO, subjects.into_iter().map(|(_, ts)| ts).collect())
    } else {
        (A::LOTO, trials.iter().map(|&t| vec![t]).collect())
    })
}

/// Rows of `reconstruction.parquet`, filled scope by scope.
#[derive(Default)]
struct ReconstructionRows {
    scope: Strings,
    group: Strings,
    validation: Strings,
    k: Vec<u32>,
    rms: Vec<f64>,
    worst: Vec<f64>,
    n_postures: Vec<u64>,
    n_folds: Vec<Option<u32>>,
}

impl ReconstructionRows {
    fn push(&mut self, s: &Scope, validation: &str, errors: &[ReconstructionError], postures: usize, folds: Option<usize>) {
        for e in errors {
            self.scope.push(Some(if s.group.is_some() { A::GROUP } else { A::POOLED }));
            self.group.push(s.group.as_deref());
            self.validation.push(Some(validation));
            self.k.push(e.k as u32);
            self.rms.push(e.rms);
            self.worst.push(e.worst);
            self.n_postures.push(postures as u64);
            self.n_folds.push(folds.map(|f| f as u32));
        }
    }

    fn table(self, threshold_rad: f64) -> Table {
        let h = self.k.len();
        Table::new(h, vec![
            Column::new(A::SCOPE, self.scope),
            Column::new(Y::GROUP, self.group),
            Column::new(A::VALIDATION, self.validation),
            Column::new(A::K, self.k),
            Column::new(A::RMS, self.rms),
            Column::new(A::WORST, self.worst),
            Column::new(Y::N_POSTURES, self.n_postures),
            Column::new(A::N_FOLDS, self.n_folds),
            Column::new(A::THRESHOLD, vec![threshold_rad; h]),
        ])
    }
}

/// `reconstruction.parquet`: per scope, the in-sample error and, where folds can be made and
/// trained, the cross-validated one; notes for scopes left without.
fn reconstruction(set: &PostureSet, rows: &[Vec<f64>], scatters: &[Scatter], scopes: &[Scope], p: &AnalysisParams, n: usize, notes: &mut Vec<String>) -> Table {
    let mut out = ReconstructionRows::default();
    for s in scopes {
        let postures: Vec<f64> = s.trials.iter().flat_map(|&t| rows[t].iter().copied()).collect();
        let m = postures.len() / n;
        let errors = synergy::in_sample(&s.pca, &postures);
        if s.group.is_none() {
            let deg = p.threshold_deg;
            notes.insert(0, match synergy::enough_synergies(&errors, deg.to_radians()) {
                Some(k) => format!("pooled: {k} synergies rebuild the postures within {deg} ° RMS (in sample)"),
                None => format!("pooled: no number of synergies rebuilds the postures within {deg} ° RMS"),
            });
        }
        out.push(s, A::IN_SAMPLE, &errors, m, None);
        let Some((rule, fold_sets)) = folds(set, &s.trials, p.cross_validation) else { continue };
        if p.cross_validation == CrossValidation::LeaveOneSubjectOut && rule != A::LOSO {
            notes.push(format!("{}: one subject only, cross-validated leaving one trial out", s.name));
        }
        // the scope's trials, renumbered 0…
        let local: Vec<&[f64]> = s.trials.iter().map(|&t| rows[t].as_slice()).collect();
        let local_scatters: Vec<Scatter> = s.trials.iter().map(|&t| scatters[t].clone()).collect();
        let at = |t: usize| s.trials.iter().position(|&u| u == t).unwrap_or(0);
        let local_folds: Vec<Vec<usize>> = fold_sets.iter().map(|f| f.iter().map(|&t| at(t)).collect()).collect();
        match synergy::cross_validated(n, &local, &local_scatters, &local_folds) {
            Ok(e) => out.push(s, rule, &e, m, Some(local_folds.len())),
            Err(e) => notes.push(format!("warning: {}: no {rule} errors, a fold's other trials give no PCA ({e})", s.name)),
        }
    }
    out.table(p.threshold_deg.to_radians())
}

/// `similarity.parquet`: for every ordered pair of synergy sets (pooled, each group, the
/// published matrix), each synergy of the first with its match in the second and the
/// principal angles of their first-k subspaces.
fn similarity(sets: &[(String, Vec<Vec<f64>>)]) -> Table {
    let (mut a, mut b, mut syn, mut matched) = (Strings::default(), Strings::default(), Strings::default(), Strings::default());
    let (mut k_col, mut cosine, mut angle, mut overlap) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, (na, sa)) in sets.iter().enumerate() {
        for (j, (nb, sb)) in sets.iter().enumerate() {
            if i == j {
                continue;
            }
            let m = synergy::matched_cosines(sa, sb);
            let kk = sa.len().min(sb.len());
            let angles: Vec<Vec<f64>> = (1..=kk).map(|k| synergy::principal_angles(sa, sb, k)).collect();
            for (k, mk) in m.iter().enumerate() {
                a.push(Some(na));
                b.push(Some(nb));
                syn.push(Some(&Y::synergy(k)));
                matched.push(mk.map(|(j, _)| Y::synergy(j)).as_deref());
                k_col.push(k as u32 + 1);
                cosine.push(mk.map(|(_, c)| c));
                let th = angles.get(k);
                angle.push(th.and_then(|t| t.last().copied()));
                overlap.push(th.map(|t| t.iter().map(|x| x.cos().powi(2)).sum::<f64>() / t.len() as f64));
            }
        }
    }
    Table::new(k_col.len(), vec![
        Column::new(A::A, a),
        Column::new(A::B, b),
        Column::new(Y::SYNERGY, syn),
        Column::new(A::K, k_col),
        Column::new(A::MATCH, matched),
        Column::new(A::ABS_COSINE, cosine),
        Column::new(A::PRINCIPAL_ANGLE, angle),
        Column::new(A::OVERLAP, overlap),
    ])
}

/// `bootstrap.parquet`: per scope, synergy and quantity (its share of the variance, each
/// joint's loading) the estimate and its percentile interval over resamples of the scope's
/// trials.
fn bootstrap(scatters: &[Scatter], scopes: &[Scope], p: &AnalysisParams, joints: &[String], notes: &mut Vec<String>) -> Table {
    let (mut scope, mut group, mut syn, mut quantity) = (Strings::default(), Strings::default(), Strings::default(), Strings::default());
    let (mut component, mut estimate, mut lo, mut hi, mut drawn, mut failed) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (si, s) in scopes.iter().enumerate() {
        if p.bootstrap == 0 {
            break;
        }
        let trials: Vec<Scatter> = s.trials.iter().map(|&t| scatters[t].clone()).collect();
        // each scope its own stream, from the one seed
        let seed = crate::random::SplitMix64::new(p.seed.wrapping_add(si as u64)).next_u64();
        let b = synergy::bootstrap(&trials, &s.pca, p.bootstrap, seed, p.confidence);
        if b.failed > 0 {
            notes.push(format!("warning: {}: {} of {} bootstrap resamples gave no PCA (too few distinct postures drawn); intervals from the rest", s.name, b.failed, b.resamples));
        }
        let explained = s.pca.explained();
        for k in 0..explained.len() {
            let mut row = |q: &str, est: f64, iv: synergy::Interval| {
                scope.push(Some(if s.group.is_some() { A::GROUP } else { A::POOLED }));
                group.push(s.group.as_deref());
                syn.push(Some(&Y::synergy(k)));
                quantity.push(Some(q));
                component.push(k as u32 + 1);
                estimate.push(est);
                lo.push(Some(iv[0]).filter(|v| v.is_finite()));
                hi.push(Some(iv[1]).filter(|v| v.is_finite()));
                drawn.push(b.resamples as u32);
                failed.push(b.failed as u32);
            };
            row(Y::EXPLAINED, explained[k], b.explained[k]);
            for (i, j) in joints.iter().enumerate() {
                row(j, s.pca.synergies[k][i], b.loadings[k][i]);
            }
        }
    }
    let h = component.len();
    Table::new(h, vec![
        Column::new(A::SCOPE, scope),
        Column::new(Y::GROUP, group),
        Column::new(Y::SYNERGY, syn),
        Column::new(Y::COMPONENT, component),
        Column::new(A::QUANTITY, quantity),
        Column::new(A::ESTIMATE, estimate),
        Column::new(A::CI_LOW, lo),
        Column::new(A::CI_HIGH, hi),
        Column::new(A::CONFIDENCE, vec![p.confidence; h]),
        Column::new(A::N_RESAMPLES, drawn),
        Column::new(A::N_FAILED, failed),
    ])
}

/// Stage `synergy-analysis`.
pub struct SynergyAnalysisStage;

impl Stage for SynergyAnalysisStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let StageParams::SynergyAnalysis(p) = &io.config.settings else {
            return Err(Error::internal("synergy-analysis", "stage without its parameters"));
        };
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let n = joints.len();
        let samples = if ds.posture.samples_per_trial() { Some(io.input("samples")?) } else { None };
        let postures = io.input("postures")?;
        let set = read_postures(&postures, samples.as_deref(), &joints)?;
        if set.trials.is_empty() {
            return Err(Error::data("stage synergy-analysis", "needs recorded trials (stage ingest); imported synergies have none to analyse"));
        }
        let rows = trial_rows(&set, n);
        let scatters: Vec<Scatter> = rows.iter().map(|r| Scatter::of(r, n)).collect();
        let pooled = synergy::pca(&set.pca_postures, n).map_err(|e| Error::data("stage synergy-analysis", crate::Cause::value(e)))?;
        let mut scopes = vec![Scope { group: None, name: A::POOLED.into(), trials: (0..set.trials.len()).collect(), pca: pooled }];
        let column = grouping(io)?;
        if let Some(c) = &column {
            let groups = groups_of(&set, c, &postures)?;
            let pcas = group_pcas(&set, &groups, c, n)?;
            scopes.extend(groups.into_iter().zip(pcas).map(|((g, trials), pca)| Scope { name: format!("{c}={g}"), group: Some(g), trials, pca }));
        }
        let mut sets: Vec<(String, Vec<Vec<f64>>)> = scopes.iter().map(|s| (s.name.clone(), s.pca.synergies.clone())).collect();
        if let Some(dir) = &p.compare {
            let s = synergy::read_synergies_csv(&dir.join(COMPARE_FILE), &joints, synergy::ORTHONORMALITY_TOL)?;
            let name = dir.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_else(|| "published".into());
            sets.push((format!("{}{name}", A::COMPARE_PREFIX), (0..s.ncols()).map(|k| (0..n).map(|i| s[(i, k)]).collect()).collect()));
        }
        let mut notes = Vec::new();
        let recon = reconstruction(&set, &rows, &scatters, &scopes, p, n, &mut notes);
        let outputs = vec![
            io.table("reconstruction", recon),
            io.table("similarity", similarity(&sets)),
            io.table("bootstrap", bootstrap(&scatters, &scopes, p, &joints, &mut notes)),
        ];
        Ok(Computed::new(outputs, notes))
    }
}
