//! Stage `pca`: postures → `synergies.parquet` and `variance.parquet`; the writers of both
//! tables and the reader of `synergies.parquet` (S̃ back as a matrix).

use crate::report::{Column, Table};

use super::ingest::{read_postures, PostureSet};
use crate::pipeline::{PcaParams, StageParams};
use super::columns::synergies as Y;
use super::stage::{Computed, Stage, StageIo};
use crate::error::{Error, Result};
use crate::synergy::{self, Pca};

/// `synergies.parquet`: one row per joint (hand order): `joint`, `mean_rad` (the mean
/// posture), then S1…Sk (the columns of the synergy matrix S̃, dimensionless unit-vector
/// components; `synergies[k]` is column k).
pub fn synergies_table(mean: &[f64], synergies: &[Vec<f64>], joint_names: &[String]) -> Table {
    let n = joint_names.len();
    let mut cols = vec![
        Column::new(Y::JOINT, joint_names.to_vec()),
        Column::new(Y::MEAN, mean.to_vec()),
    ];
    for (k, s) in synergies.iter().enumerate() {
        cols.push(Column::new(Y::synergy(k), s.clone()));
    }
    Table::new(n, cols)
}

/// The synergy matrix S̃ read back from `synergies.parquet` (n × k, columns S1…Sk: all n from
/// a PCA, possibly fewer from an import; rows in the hand's joint order).
pub fn read_synergies(path: &std::path::Path, joint_names: &[String]) -> crate::Result<nalgebra::DMatrix<f64>> {
    let df = crate::report::read_parquet(path)?;
    let bad = |m: crate::Cause| crate::Error::parquet(path, m);
    let joints = df
        .column(Y::JOINT)
        .and_then(|c| c.str())
        .map_err(|e| bad(e.into()))?;
    let names: Vec<&str> = (0..df.height())
        .map(|i| joints.get(i).unwrap_or(""))
        .collect();
    if names != joint_names.iter().map(String::as_str).collect::<Vec<_>>() {
        return Err(bad(format!(
            "joints {names:?} are not the hand's {joint_names:?}"
        )
        .into()));
    }
    let n = joint_names.len();
    let k_cols = (1..=n)
        .take_while(|&k| df.column(&Y::synergy(k - 1)).is_ok())
        .count();
    if k_cols == 0 {
        return Err(bad("no synergy columns S1…".into()));
    }
    let mut s = nalgebra::DMatrix::<f64>::zeros(n, k_cols);
    for k in 0..k_cols {
        let col = df
            .column(&Y::synergy(k))
            .and_then(|c| c.f64())
            .map_err(|e| bad(e.into()))?;
        for i in 0..n {
            s[(i, k)] = col
                .get(i)
                .ok_or_else(|| bad(format!("null in S{}", k + 1).into()))?;
        }
    }
    Ok(s)
}

/// `variance.parquet`: one row per synergy: `synergy`, `component`, `variance_rad2`, `std_rad`,
/// `explained_fraction`, `cumulative_fraction`, `n_postures`.
pub fn variance_table(pca: &Pca) -> Table {
    let n = pca.variance.len();
    let cols = vec![
        Column::new(Y::SYNERGY,
            (0..n).map(Y::synergy).collect::<Vec<_>>(),
        ),
        Column::new(Y::COMPONENT, (1..=n as u32).collect::<Vec<_>>()),
        Column::new(Y::VARIANCE, pca.variance.clone()),
        Column::new(Y::STD,
            pca.variance.iter().map(|v| v.sqrt()).collect::<Vec<_>>(),
        ),
        Column::new(Y::EXPLAINED, pca.explained()),
        Column::new(Y::CUMULATIVE, pca.cumulative()),
        Column::new(Y::N_POSTURES, vec![pca.n_postures as u64; n]),
    ];
    Table::new(n, cols)
}

/// The trials of each value of the recordings column `column` (`subject` or `object`), in
/// order of first appearance: (value, trial indices into `set.trials`). A trial without that
/// column's value is an error.
pub fn groups_of(set: &PostureSet, column: &str, postures: &std::path::Path) -> Result<Vec<(String, Vec<usize>)>> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (t, label) in set.trials.iter().enumerate() {
        let Some(g) = label.key(column) else {
            return Err(Error::data(format!("stage pca: group_by = \"{column}\" ({})", postures.display()), format!("trial {} of object {} has no `{column}`: PCA groups by `subject` where the recordings have one, `object`, or a column listed in `columns.groups` of dataset.toml", label.trial, label.object)));
        };
        match groups.iter_mut().find(|(v, _)| v == g) {
            Some((_, ts)) => ts.push(t),
            None => groups.push((g.to_string(), vec![t])),
        }
    }
    Ok(groups)
}

/// The PCA postures of the trials `trials` (sorted indices into `set.trials`), row-major, in
/// the order PCA takes them.
pub fn postures_of(set: &PostureSet, trials: &[usize], n: usize) -> Vec<f64> {
    let mut keep = vec![false; set.trials.len()];
    trials.iter().for_each(|&t| keep[t] = true);
    set.pca_postures
        .chunks_exact(n)
        .zip(&set.pca_trial)
        .filter(|(_, &t)| keep[t as usize])
        .flat_map(|(row, _)| row.iter().copied())
        .collect()
}

/// PCA of each group's postures, with what a failure means for the reader.
pub fn group_pcas(set: &PostureSet, groups: &[(String, Vec<usize>)], column: &str, n: usize) -> Result<Vec<Pca>> {
    groups
        .iter()
        .map(|(g, trials)| {
            synergy::pca(&postures_of(set, trials, n), n)
                .map_err(|e| Error::data(format!("stage pca, {column} {g}"), crate::Cause::value(e)))
        })
        .collect()
}

/// `synergies_by_group.parquet`: `synergies_table`'s rows per group, with `group_by` (the
/// column) and `group` (its value) first.
pub fn synergies_by_group_table(column: &str, groups: &[(String, Vec<usize>)], pcas: &[Pca], joint_names: &[String]) -> Table {
    stack(column, groups, pcas, |p| synergies_table(&p.mean, &p.synergies, joint_names))
}

/// `variance_by_group.parquet`: `variance_table`'s rows per group, with `group_by` and `group`.
pub fn variance_by_group_table(column: &str, groups: &[(String, Vec<usize>)], pcas: &[Pca]) -> Table {
    stack(column, groups, pcas, variance_table)
}

/// One table of each group's table, one under the other, labelled.
fn stack(column: &str, groups: &[(String, Vec<usize>)], pcas: &[Pca], table: impl Fn(&Pca) -> Table) -> Table {
    let parts: Vec<Table> = pcas.iter().map(table).collect();
    let height: usize = parts.iter().map(Table::height).sum();
    let mut names = crate::report::Strings::default();
    for ((g, _), t) in groups.iter().zip(&parts) {
        (0..t.height()).for_each(|_| names.push(Some(g)));
    }
    let mut cols = vec![Column::new(Y::GROUP_BY, vec![column; height]), Column::new(Y::GROUP, names)];
    if let Some(first) = parts.first() {
        for (c, col) in first.columns().iter().enumerate() {
            cols.push(Column::concat(col.name(), parts.iter().map(|t| &t.columns()[c])));
        }
    }
    Table::new(height, cols)
}

/// Stage `pca`: the postures (every sample under the every-sample rule) → S̃ and variances.
pub struct PcaStage;

impl Stage for PcaStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let samples = if ds.posture.samples_per_trial() { Some(io.input("samples")?) } else { None };
        let postures = io.input("postures")?;
        let set = read_postures(&postures, samples.as_deref(), &joints)?;
        let p = synergy::pca(&set.pca_postures, joints.len()).map_err(|e| {
            Error::data(
                format!("{}: stage pca", ds.config_path.display()),
                crate::Cause::value(e),
            )
        })?;
        let show: Vec<String> = p
            .cumulative()
            .iter()
            .take(5)
            .enumerate()
            .map(|(k, c)| format!("S1–S{}: {:.1} %", k + 1, 100.0 * c))
            .collect();
        let mut notes = vec![format!(
            "PCA of {} postures; cumulative variance {}",
            p.n_postures,
            show.join(", ")
        )];
        // directions with no variance of their own: any orthonormal completion would do
        let carrying = p.explained().iter().filter(|&&e| e > 1e-12).count();
        if carrying < joints.len() {
            notes.push(format!(
                "warning: only S1–S{carrying} carry variance; S{}–S{} are arbitrary directions of a subspace the postures never visit",
                carrying + 1,
                joints.len()
            ));
        }
        let mut outputs = vec![
            io.table("synergies", synergies_table(&p.mean, &p.synergies, &joints)),
            io.table("variance", variance_table(&p)),
        ];
        if let Some(StageParams::Pca(PcaParams { group_by: Some(column) })) = Some(&io.config.settings) {
            let groups = groups_of(&set, column, &postures)?;
            let pcas = group_pcas(&set, &groups, column, joints.len())?;
            let first: Vec<String> = groups
                .iter()
                .zip(&pcas)
                .map(|((g, _), p)| format!("{g}: {:.1} %", 100.0 * p.explained()[0]))
                .collect();
            notes.push(format!("PCA per {column} ({} groups); S1 explains {}", groups.len(), first.join(", ")));
            outputs.push(io.table("synergies_by_group", synergies_by_group_table(column, &groups, &pcas, &joints)));
            outputs.push(io.table("variance_by_group", variance_by_group_table(column, &groups, &pcas)));
        }
        Ok(Computed::new(outputs, notes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{commit, write_temp, Output};

    /// Writes `table` to `path` as the stages do.
    fn write(path: &std::path::Path, table: Table) {
        let mut out = Output::table(path.to_path_buf(), table);
        let tmp = write_temp(&mut out).unwrap();
        commit(&[(tmp, path.to_path_buf())]).unwrap();
    }

    #[test]
    fn synergies_come_back_as_written_bit_for_bit_and_other_joints_are_refused() {
        let joints: Vec<String> = ["A", "B", "C"].iter().map(|s| s.to_string()).collect();
        // two synergies of three joints: an import may hold fewer than n
        let s = [vec![0.6, 0.8, 0.0], vec![-0.8, 0.6, 1.0 / 3.0]];
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("synergies.parquet");
        write(&path, synergies_table(&[0.1, -0.2, 1e-300], &s, &joints));
        let back = read_synergies(&path, &joints).unwrap();
        assert_eq!((back.nrows(), back.ncols()), (3, 2));
        for (k, col) in s.iter().enumerate() {
            for (i, v) in col.iter().enumerate() {
                assert_eq!(back[(i, k)].to_bits(), v.to_bits());
            }
        }
        let other: Vec<String> = ["A", "C", "B"].iter().map(|s| s.to_string()).collect();
        let e = read_synergies(&path, &other).unwrap_err().to_string();
        assert!(e.contains("are not the hand's"), "{e}");
    }

    #[test]
    fn the_variance_table_holds_the_pca_as_computed() {
        let p = Pca {
            n_postures: 9,
            mean: vec![0.0; 2],
            synergies: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
            variance: vec![0.3, 0.1],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("variance.parquet");
        write(&path, variance_table(&p));
        let t = crate::report::read_parquet(&path).unwrap();
        let f = |c: &str| -> Vec<f64> {
            let col = t.column(c).unwrap().f64().unwrap().clone();
            (0..t.height()).map(|i| col.get(i).unwrap()).collect()
        };
        assert_eq!(f(Y::VARIANCE), vec![0.3, 0.1]);
        assert_eq!(f(Y::STD), vec![0.3f64.sqrt(), 0.1f64.sqrt()]);
        // explained: v / Σv, cumulative: running sum, as written out here
        assert_eq!(f(Y::EXPLAINED), vec![0.3 / (0.3 + 0.1), 0.1 / (0.3 + 0.1)]);
        let cum = f(Y::CUMULATIVE);
        assert_eq!(cum[0], 0.3 / (0.3 + 0.1));
        assert!((cum[1] - 1.0).abs() <= f64::EPSILON);
        let names = t.column(Y::SYNERGY).unwrap().str().unwrap().clone();
        assert_eq!((names.get(0), names.get(1)), (Some("S1"), Some("S2")));
        let n = t.column(Y::N_POSTURES).unwrap().u64().unwrap().clone();
        assert_eq!(n.get(1), Some(9));
    }
}
