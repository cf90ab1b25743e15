//! The synergy-subset sweep (SPEC §5–§6): for each object and stiffness point, for each chosen
//! subset 𝒮 of the full synergy matrix's columns, force closure with its margin and Gabiccini's
//! optimal Ψ_f, Ψ_τ, Ψ_η.
//!
//! Structure used, exactly (a test compares with solving every subset independently):
//! when e_s = e, range F_𝒮 = range F, so the admissible forces, and with them force closure,
//! its margin, Ψ_f and Ψ_τ, are the full set's; when e_s = 0 the only internal force is 0, so
//! the grasp is not force-closure (margin 0) and every cost is infeasible (f_n ≥ f_min > 0);
//! when the force-closure solve's dual is a Farkas certificate that no admissible force has
//! every normal component positive, every cost is infeasible without its solve.

use faer::Mat;
use rayon::prelude::*;

use crate::force::{force_closure, ContactCone, Solver, Status, CERTIFIED_F_MIN};
use crate::grasp::{optimal_cost, Cost, GraspMatrices};

/// Which subsets of n synergies to visit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SubsetFamily {
    /// All 2ⁿ − 1 non-empty subsets.
    All,
    /// S1, S1–S2, …, S1–Sn.
    NestedForward,
    /// Sn, Sn–Sn−1, …, Sn–S1.
    NestedBackward,
    /// Each synergy alone.
    Singles,
}

/// Bit mask of the first k synergies (nested-forward).
pub fn forward_mask(k: usize) -> u32 {
    ((1u64 << k) - 1) as u32
}

/// Bit mask of the last k of n synergies (nested-backward).
pub fn backward_mask(n: usize, k: usize) -> u32 {
    forward_mask(k) << (n - k)
}

/// The subsets (bit k = synergy S_{k+1}) of the given families, each once, in increasing order.
pub fn subsets(n: usize, families: &[SubsetFamily]) -> Vec<u32> {
    assert!((1..=31).contains(&n), "1 to 31 synergies");
    let mut v: Vec<u32> = Vec::new();
    for f in families {
        match f {
            SubsetFamily::All => v.extend(1..=forward_mask(n)),
            SubsetFamily::NestedForward => v.extend((1..=n).map(forward_mask)),
            SubsetFamily::NestedBackward => v.extend((1..=n).map(|k| backward_mask(n, k))),
            SubsetFamily::Singles => v.extend((0..n).map(|k| 1u32 << k)),
        }
    }
    v.sort_unstable();
    v.dedup();
    v
}

/// "S1+S3+S4".
pub fn subset_name(mask: u32) -> String {
    (0..32)
        .filter(|k| mask & (1 << k) != 0)
        .map(|k| format!("S{}", k + 1))
        .collect::<Vec<_>>()
        .join("+")
}

/// One cost's outcome.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostOutcome {
    pub value: Option<f64>,
    pub status: Status,
}

/// One subset's results.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SubsetResult {
    pub mask: u32,
    pub e_s: usize,
    pub force_closure: bool,
    pub margin: Option<f64>,
    pub fc_status: Status,
    /// Ψ_f, Ψ_τ, Ψ_η in [`Cost::ALL`] order (None where the cost was not asked for).
    pub costs: [Option<CostOutcome>; 3],
    /// Interior-point iterations spent on this subset's own solves (0 for results taken
    /// from the full set or from e_s = 0): the deterministic measure of its cost.
    pub iterations: u32,
}

/// Sweep settings.
#[derive(Debug, Clone)]
pub struct SweepSettings {
    pub costs: Vec<Cost>,
    /// Every normal force ≥ f_min, N.
    pub f_min: f64,
    /// Use the structure above (false: solve every subset independently; for tests).
    pub shortcuts: bool,
    /// Which interior-point solver runs each program.
    pub solver: Solver,
}

/// Runs the chosen `masks` for one grasp (its matrices at one stiffness point), with the full
/// synergy matrix `s_full` (n × n). Subsets run in parallel; results come back in `masks` order.
pub fn sweep_grasp(
    m: &GraspMatrices,
    cones: &[ContactCone],
    s_full: &Mat<f64>,
    masks: &[u32],
    settings: &SweepSettings,
) -> Vec<SubsetResult> {
    let n = s_full.ncols();
    let full = settings
        .shortcuts
        .then(|| solve_subset(m, cones, s_full, forward_mask(n), settings, None));
    masks
        .par_iter()
        .map(|&mask| solve_subset(m, cones, s_full, mask, settings, full.as_ref()))
        .collect()
}

fn solve_subset(
    m: &GraspMatrices,
    cones: &[ContactCone],
    s_full: &Mat<f64>,
    mask: u32,
    settings: &SweepSettings,
    full: Option<&SubsetResult>,
) -> SubsetResult {
    let cols: Vec<usize> = (0..s_full.ncols())
        .filter(|k| mask & (1 << k) != 0)
        .collect();
    let s = Mat::from_fn(s_full.nrows(), cols.len(), |i, j| s_full[(i, cols[j])]);
    let e_s_basis = m.active_internal_forces(&s);
    let e_s = e_s_basis.ncols();
    let wanted = |c: Cost| settings.costs.contains(&c);
    if settings.shortcuts && e_s == 0 {
        let infeasible = Some(CostOutcome {
            value: None,
            status: Status::Infeasible,
        });
        return SubsetResult {
            mask,
            e_s,
            force_closure: false,
            margin: Some(0.0),
            fc_status: Status::Optimal,
            costs: Cost::ALL.map(|c| if wanted(c) { infeasible } else { None }),
            iterations: 0,
        };
    }
    let mut iterations = 0;
    let same_range = settings.shortcuts && e_s == m.e;
    let mut certified_infeasible = false;
    let (force_closure_v, margin, fc_status) = match (same_range, full) {
        (true, Some(f)) => (f.force_closure, f.margin, f.fc_status),
        _ => {
            let fc = force_closure(cones, &e_s_basis, m.rank_g, settings.solver);
            iterations += fc.iterations;
            // the force-closure dual proves every cost program infeasible (f_n ≥ f_min > 0
            // cannot hold): the status a solve would end with, without the solve
            certified_infeasible = settings.shortcuts
                && fc.normal_forces_infeasible
                && settings.f_min >= CERTIFIED_F_MIN;
            (fc.force_closure, fc.margin, fc.status)
        }
    };
    let mut costs = [None; 3];
    for (i, c) in Cost::ALL.iter().enumerate() {
        if !wanted(*c) {
            continue;
        }
        let reuse = same_range && *c != Cost::SynergyTorque;
        costs[i] = match (reuse, full) {
            (true, Some(f)) => f.costs[i],
            _ if certified_infeasible => Some(CostOutcome {
                value: None,
                status: Status::Infeasible,
            }),
            _ => {
                let o = optimal_cost(
                    m,
                    &s,
                    &e_s_basis,
                    cones,
                    *c,
                    settings.f_min,
                    settings.solver,
                );
                iterations += o.iterations;
                Some(CostOutcome {
                    value: o.objective,
                    status: o.status,
                })
            }
        };
    }
    SubsetResult {
        mask,
        e_s,
        force_closure: force_closure_v,
        margin,
        fc_status,
        costs,
        iterations,
    }
}

/// The minimal force-closure subsets (the antichain: force-closure, with no force-closure
/// proper subset among `results`), in mask order.
pub fn minimal_force_closure(results: &[SubsetResult]) -> Vec<u32> {
    let fc: Vec<u32> = results
        .iter()
        .filter(|r| r.force_closure)
        .map(|r| r.mask)
        .collect();
    fc.iter()
        .copied()
        .filter(|&a| !fc.iter().any(|&b| b != a && b & a == b))
        .collect()
}

/// Subsets per work unit at most: a grasp with more is split, so shards balance even when a
/// dataset has fewer grasps than a cluster has shards.
pub const UNIT_SUBSETS: usize = 2048;

/// One piece of a sweep's work: the subsets `masks[start..end]` of the grasp of object
/// `object` (its index in the sweep's object order) at stiffness point `point`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct WorkUnit {
    pub point: usize,
    pub object: usize,
    pub start: usize,
    pub end: usize,
}

/// The work units of a sweep, in report order (point, object, subsets): `grasps[p][o]` is
/// (contacts, e) of object o at point p, which the cost estimate needs.
pub fn work_units(grasps: &[Vec<(usize, usize)>], n_masks: usize) -> Vec<WorkUnit> {
    let mut v = Vec::new();
    for (point, objects) in grasps.iter().enumerate() {
        for object in 0..objects.len() {
            let mut start = 0;
            while start < n_masks {
                let end = (start + UNIT_SUBSETS).min(n_masks);
                v.push(WorkUnit {
                    point,
                    object,
                    start,
                    end,
                });
                start = end;
            }
        }
    }
    v
}

/// Estimated work of one subset of `size` synergies on a grasp with `contacts` contacts and
/// e = `e`: each program's interior-point iteration costs about (cone rows) × (variables)², the
/// rows growing with the contacts and the variables with e_s ≤ min(size, e).
pub fn subset_cost(contacts: usize, e: usize, size: u32) -> u64 {
    let vars = (size as usize).min(e) as u64 + 1;
    (contacts as u64).max(1) * vars * vars
}

/// Estimated work of each unit.
pub fn unit_costs(units: &[WorkUnit], grasps: &[Vec<(usize, usize)>], masks: &[u32]) -> Vec<u64> {
    units
        .iter()
        .map(|u| {
            let (c, e) = grasps[u.point][u.object];
            masks[u.start..u.end]
                .iter()
                .map(|m| subset_cost(c, e, m.count_ones()))
                .sum()
        })
        .collect()
}

/// Deals units to `shards` shards balanced by estimated cost: longest first, each to the
/// least-loaded shard (ties: lowest index), so the largest shard is within one unit of the
/// mean. Returns each unit's shard (0-based). Deterministic: depends only on the costs.
pub fn assign_shards(costs: &[u64], shards: usize) -> Vec<usize> {
    assert!(shards >= 1, "at least one shard");
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0u64; shards];
    let mut of = vec![0; costs.len()];
    for u in order {
        let s = (0..shards)
            .min_by_key(|&s| (load[s], s))
            .expect("shards ≥ 1");
        load[s] += costs[u];
        of[u] = s;
    }
    of
}

#[cfg(test)]
mod shard_tests {
    use super::*;

    #[test]
    fn shards_balance_by_cost_and_cover_every_unit_once() {
        // 3 points × 5 objects of varied size, all 2^15 − 1 subsets: units of ≤ 2048 subsets
        let grasps: Vec<Vec<(usize, usize)>> = (0..3)
            .map(|p| (0..5).map(|o| (3 + 2 * o, 3 + 3 * o + p)).collect())
            .collect();
        let masks = subsets(15, &[SubsetFamily::All]);
        let units = work_units(&grasps, masks.len());
        assert_eq!(units.len(), 3 * 5 * 32767usize.div_ceil(UNIT_SUBSETS));
        // units tile each grasp's subsets in order
        for w in units.windows(2) {
            let (a, b) = (w[0], w[1]);
            assert!(b.start == a.end || (b.start == 0 && a.end == masks.len()));
        }
        let costs = unit_costs(&units, &grasps, &masks);
        let direct: u64 = grasps
            .iter()
            .flatten()
            .map(|&(c, e)| {
                masks
                    .iter()
                    .map(|m| subset_cost(c, e, m.count_ones()))
                    .sum::<u64>()
            })
            .sum();
        assert_eq!(costs.iter().sum::<u64>(), direct);
        for n in [1, 2, 4, 7, 64] {
            let of = assign_shards(&costs, n);
            assert_eq!(of, assign_shards(&costs, n), "deterministic");
            let mut load = vec![0u64; n];
            for (u, &s) in of.iter().enumerate() {
                assert!(s < n);
                load[s] += costs[u];
            }
            // longest-first greedy: no shard exceeds the mean by more than one unit
            let mean = direct as f64 / n as f64;
            let biggest = *costs.iter().max().unwrap() as f64;
            let max = *load.iter().max().unwrap() as f64;
            assert!(max <= mean + biggest, "n = {n}: {load:?}");
            if n <= units.len() {
                assert!(load.iter().all(|&l| l > 0), "n = {n}: an idle shard");
            }
        }
    }

    #[test]
    fn a_bigger_subset_costs_more_up_to_e() {
        assert!(subset_cost(11, 15, 5) > subset_cost(11, 15, 4));
        assert_eq!(subset_cost(3, 3, 9), subset_cost(3, 3, 3));
        assert!(subset_cost(11, 9, 9) > subset_cost(3, 9, 9));
    }
}
