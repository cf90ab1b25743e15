//! Published synergy matrices and postures from CSV files, validated, in place of a PCA
//! (SPEC §4: S̃ with orthonormal columns over the hand's joints).
//!
//! `synergies.csv`: header `joint,S1,…,Sk`; one row per model joint, by name, each once (any
//! order); k ≤ n columns, orthonormal to a stated tolerance.
//! `mean_posture.csv`: header `joint,angle_rad`; one row per model joint.

use std::path::Path;

use nalgebra::DMatrix as Mat;

use crate::error::{Error, Result};
use crate::quantity::COEFFICIENT;

/// Default orthonormality tolerance: max |S̃ᵀS̃ − I| (published bases are printed to ~1e-15).
pub const ORTHONORMALITY_TOL: f64 = 1e-9;

/// A joint-by-name table read from CSV: the value columns' names and, per model joint in the
/// hand's order, its row of values. `expect`: the value columns the header must name.
fn read_joint_table(
    path: &Path,
    joints: &[String],
    expect: Option<&[&str]>,
) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = crate::paths::read_text(path)?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| Error::csv(path, 1, None, e))?
        .clone();
    if header.get(0) != Some("joint") || header.len() < 2 {
        return Err(Error::csv(
            path,
            1,
            None,
            "the header must be `joint` followed by at least one value column",
        ));
    }
    let names: Vec<String> = header.iter().skip(1).map(str::to_owned).collect();
    if let Some(want) = expect {
        if names != want {
            return Err(Error::csv(
                path,
                1,
                None,
                format!(
                    "the header must be `joint,{}`, found `joint,{}`",
                    want.join(","),
                    names.join(",")
                ),
            ));
        }
    }
    let mut rows: Vec<Option<Vec<f64>>> = vec![None; joints.len()];
    for (k, record) in reader.records().enumerate() {
        let line = k as u64 + 2;
        let record = record.map_err(|e| Error::csv(path, line, None, e))?;
        let joint = record.get(0).unwrap_or_default();
        let Some(j) = joints.iter().position(|n| n == joint) else {
            return Err(Error::csv(
                path,
                line,
                Some("joint"),
                format!(
                    "`{joint}` is not a joint of the hand (joints: {})",
                    joints.join(" ")
                ),
            ));
        };
        if rows[j].is_some() {
            return Err(Error::csv(
                path,
                line,
                Some("joint"),
                format!("joint `{joint}` appears twice"),
            ));
        }
        if record.len() != header.len() {
            return Err(Error::csv(
                path,
                line,
                None,
                format!("{} fields, the header has {}", record.len(), header.len()),
            ));
        }
        let mut values = Vec::with_capacity(names.len());
        for (c, name) in names.iter().enumerate() {
            let field = record.get(c + 1).unwrap_or_default();
            match field.parse::<f64>() {
                Ok(v) => match COEFFICIENT.check(v) {
                    Ok(v) => values.push(v),
                    Err(e) => return Err(Error::csv(path, line, Some(name), e)),
                },
                _ => {
                    return Err(Error::csv(
                        path,
                        line,
                        Some(name),
                        format!("`{field}` is not a finite number"),
                    ))
                }
            }
        }
        rows[j] = Some(values);
    }
    let missing: Vec<&str> = joints
        .iter()
        .zip(&rows)
        .filter(|(_, r)| r.is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(Error::csv(
            path,
            reader.position().line(),
            Some("joint"),
            format!("joints missing: {}", missing.join(" ")),
        ));
    }
    Ok((names, rows.into_iter().map(Option::unwrap).collect()))
}

/// Reads a synergy matrix S̃ (n joints × k synergies, rows in the hand's joint order) and checks
/// that its columns are orthonormal: max |S̃ᵀS̃ − I| ≤ `tol`, else the error says by how much
/// and where.
pub fn read_synergies_csv(path: &Path, joints: &[String], tol: f64) -> Result<Mat<f64>> {
    let (names, rows) = read_joint_table(path, joints, None)?;
    let (n, k) = (joints.len(), names.len());
    if k > n {
        return Err(Error::csv(
            path,
            1,
            None,
            format!("{k} synergy columns for {n} joints: at most {n} can be orthonormal"),
        ));
    }
    let s = Mat::from_fn(n, k, |i, c| rows[i][c]);
    let gram = s.transpose() * &s;
    let (mut worst, mut at) = (0.0f64, (0, 0));
    for a in 0..k {
        for b in 0..k {
            let off = (gram[(a, b)] - if a == b { 1.0 } else { 0.0 }).abs();
            if off > worst {
                worst = off;
                at = (a, b);
            }
        }
    }
    if worst > tol {
        let what = if at.0 == at.1 {
            format!("column {} has squared norm {:.3e}", names[at.0], gram[at])
        } else {
            format!(
                "columns {} and {} have inner product {:.3e}",
                names[at.0], names[at.1], gram[at]
            )
        };
        return Err(Error::csv(path, 1, None, format!("synergy columns are not orthonormal: max |SᵀS − I| = {worst:.3e} > tolerance {tol:e} ({what})")));
    }
    Ok(s)
}

/// Reads a posture (rad, one angle per model joint, in the hand's joint order).
pub fn read_posture_csv(path: &Path, joints: &[String]) -> Result<Vec<f64>> {
    let (_, rows) = read_joint_table(path, joints, Some(&["angle_rad"]))?;
    Ok(rows.into_iter().map(|r| r[0]).collect())
}
