//! Stage `pca`: postures → `synergies.parquet` and `variance.parquet`; the writers of both
//! tables and the reader of `synergies.parquet` (S̃ back as a matrix).

use crate::report::{Column, Table};

use super::ingest::read_postures;
use super::columns::synergies as Y;
use super::stage::{Computed, Stage, StageIo};
use crate::dataset::PostureRule;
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
pub fn read_synergies(path: &std::path::Path, joint_names: &[String]) -> crate::Result<faer::Mat<f64>> {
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
    let mut s = faer::Mat::<f64>::zeros(n, k_cols);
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

/// Stage `pca`: the postures (every sample under the every-sample rule) → S̃ and variances.
pub struct PcaStage;

impl Stage for PcaStage {
    fn compute(&self, io: &mut StageIo) -> Result<Computed> {
        let ds = io.ds;
        let joints = ds.hand.joint_names_owned();
        let samples = match ds.posture {
            PostureRule::EverySample {} => Some(io.input("samples")?),
            _ => None,
        };
        let set = read_postures(&io.input("postures")?, samples.as_deref(), &joints)?;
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
        let outputs = vec![
            io.table("synergies", synergies_table(&p.mean, &p.synergies, &joints)),
            io.table("variance", variance_table(&p)),
        ];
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
