//! The sweep stage's parameters: the stiffness grid, f_min, costs, subset families and the
//! solver's stopping rules, as a pipeline file writes them and as checked.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::at::At;
use crate::error::Result;
use crate::force::{Solver, SolverSettings};
use crate::grasp::{Cost, Stiffness, NOMINAL_K_SS, NOMINAL_K_STRU};
use crate::sweep::SubsetFamily;

/// A `[[stage]]` entry named `sweep`: its parameters as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepEntry {
    #[serde(default)]
    pub(super) outputs: BTreeMap<String, String>,
    k_stru: Option<OneOrMany>,
    k_ss: Option<OneOrMany>,
    f_min: Option<f64>,
    costs: Option<Vec<String>>,
    subsets: Option<Vec<SubsetFamily>>,
    solver: Option<Solver>,
    tolerances: Option<Tolerances>,
    // signed, so that a negative count is our message at its field, not serde's
    max_iter: Option<i64>,
    stiffness: Option<StiffnessGrid>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

impl OneOrMany {
    fn values(&self) -> Vec<f64> {
        match self {
            OneOrMany::One(v) => vec![*v],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// The sweep's `tolerances = { … }`: any stopping tolerance of [`SolverSettings`], the rest
/// at their defaults.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Tolerances {
    feas: Option<f64>,
    gap_abs: Option<f64>,
    gap_rel: Option<f64>,
    infeas: Option<f64>,
}

/// Which stiffness points the sweep visits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffnessGrid {
    /// Every (k_ss, k_stru) pair of the two lists.
    #[default]
    Grid,
    /// One stiffness varied at a time around the nominal point (k_ss = 100 N·mm/rad,
    /// k_stru = 1 N/mm), as in the paper's figures: each k_ss at nominal k_stru, each k_stru at
    /// nominal k_ss (the nominal point once).
    Cross,
}

/// Parameters of the `sweep` stage.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepParams {
    /// Joint stiffness values k_ss, N·mm/rad.
    pub k_ss: Vec<f64>,
    /// Structural stiffness values k_stru, N/mm.
    pub k_stru: Vec<f64>,
    /// f_min, N.
    pub f_min: f64,
    pub costs: Vec<Cost>,
    pub subsets: Vec<SubsetFamily>,
    /// Backend and stopping rules of every solve (both backends under the same tolerances).
    pub solver: SolverSettings,
    pub grid: StiffnessGrid,
}

impl SweepParams {
    /// The stiffness points, in run order (each value checked at load).
    pub fn points(&self) -> Vec<Stiffness> {
        let pairs: Vec<(f64, f64)> = match self.grid {
            StiffnessGrid::Grid => self
                .k_ss
                .iter()
                .flat_map(|&a| self.k_stru.iter().map(move |&b| (a, b)))
                .collect(),
            StiffnessGrid::Cross => {
                let mut v: Vec<(f64, f64)> =
                    self.k_ss.iter().map(|&a| (a, NOMINAL_K_STRU)).collect();
                for &b in &self.k_stru {
                    if !v.contains(&(NOMINAL_K_SS, b)) {
                        v.push((NOMINAL_K_SS, b));
                    }
                }
                v
            }
        };
        pairs
            .into_iter()
            .filter_map(|(k_ss, k_stru)| Stiffness::new(k_stru, k_ss).ok())
            .collect()
    }
}

/// Nominal f_min, N (Gabiccini & Bicchi, Table III).
pub const NOMINAL_F_MIN: f64 = 0.1;

/// The sweep's parameters: stiffness grid, f_min, costs (each once), subset families.
pub(super) fn sweep_params(at: &At, e: &SweepEntry) -> Result<SweepParams> {
    let SweepEntry {
        k_stru,
        k_ss,
        f_min,
        costs: cost_names,
        subsets,
        solver,
        tolerances,
        max_iter,
        stiffness,
        ..
    } = e;
    let k_ss = k_ss
        .as_ref()
        .map(OneOrMany::values)
        .unwrap_or(vec![NOMINAL_K_SS]);
    let k_stru = k_stru
        .as_ref()
        .map(OneOrMany::values)
        .unwrap_or(vec![NOMINAL_K_STRU]);
    at.positive("k_ss", &k_ss)?;
    at.positive("k_stru", &k_stru)?;
    for (name, values, unit) in [("k_ss", &k_ss, "N·mm/rad"), ("k_stru", &k_stru, "N/mm")] {
        for &v in values.iter() {
            Stiffness::check(name, v, unit).map_err(|e| at.err(name, crate::Cause::value(e)))?;
        }
    }
    let f_min = f_min.unwrap_or(NOMINAL_F_MIN);
    at.positive("f_min", &[f_min])?;
    let mut costs = Vec::new();
    for (k, c) in cost_names
        .clone()
        .unwrap_or_else(|| Cost::ALL.iter().map(|c| c.as_str().to_string()).collect())
        .iter()
        .enumerate()
    {
        match Cost::ALL.into_iter().find(|x| x.as_str() == c) {
            Some(x) if !costs.contains(&x) => costs.push(x),
            Some(_) => return Err(at.err(&format!("costs[{k}]"), format!("`{c}` is listed twice"))),
            None => {
                return Err(at.err(
                    &format!("costs[{k}]"),
                    format!("unknown cost `{c}` (costs: psi_f psi_tau psi_eta)"),
                ))
            }
        }
    }
    let subsets = subsets.clone().unwrap_or(vec![SubsetFamily::All]);
    if subsets.is_empty() {
        return Err(at.err("subsets", "needs at least one family"));
    }
    Ok(SweepParams {
        k_ss,
        k_stru,
        f_min,
        costs,
        subsets,
        solver: solver_settings(at, *solver, tolerances.as_ref(), *max_iter)?,
        grid: stiffness.unwrap_or_default(),
    })
}

/// The sweep's backend and stopping rules: the defaults, with what the entry sets, each checked.
fn solver_settings(
    at: &At,
    backend: Option<Solver>,
    tolerances: Option<&Tolerances>,
    max_iter: Option<i64>,
) -> Result<SolverSettings> {
    let mut st = SolverSettings::with_backend(backend.unwrap_or_default());
    if let Some(t) = tolerances {
        for (slot, v) in [
            (&mut st.tol_feas, t.feas),
            (&mut st.tol_gap_abs, t.gap_abs),
            (&mut st.tol_gap_rel, t.gap_rel),
            (&mut st.tol_infeas, t.infeas),
        ] {
            if let Some(v) = v {
                *slot = v;
            }
        }
    }
    if let Some(n) = max_iter {
        let (lo, hi) = crate::force::MAX_ITER_RANGE;
        st.max_iter = u32::try_from(n)
            .ok()
            .filter(|k| (lo..=hi).contains(k))
            .ok_or_else(|| at.err("max_iter", format!("{n} is not an iteration count in [{lo}, {hi}]")))?;
    }
    match st.check() {
        None => Ok(st),
        Some(("max_iter", why)) => Err(at.err("max_iter", why)),
        Some((name, why)) => Err(at.err(&format!("tolerances.{name}"), why)),
    }
}
