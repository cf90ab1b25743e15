//! The synergy-subset sweep (SPEC §5–§6): for each object and stiffness point, for each chosen
//! subset 𝒮 of the full synergy matrix's columns, force closure with its margin and Gabiccini's
//! optimal Ψ_f, Ψ_τ, Ψ_η.
//!
//! Structure used, exactly (a test compares with solving every subset independently):
//! when e_s = e, range F_𝒮 = range F, so the admissible forces, and with them force closure,
//! its margin, Ψ_f and Ψ_τ, are the full set's; when e_s = 0 the only internal force is 0, so
//! the grasp is not force-closure (margin 0) and every cost is infeasible (f_n ≥ f_min > 0);
//! when the force-closure solve's dual is a Farkas certificate that no admissible force has
//! every normal component positive, every cost is infeasible without its solve, and every
//! subset of that subset inherits the certificate (no solve at all).

use nalgebra::DMatrix as Mat;
use rayon::prelude::*;

use crate::force::{force_closure_many, ContactCone, SolverSettings, Status, CERTIFIED_F_MIN};
use crate::grasp::{optimal_costs_of, Cost, GraspMatrices};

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

/// A subset 𝒮 of the synergies as a bit mask: bit k set = synergy S_{k+1} in 𝒮.
pub type Mask = u64;

/// Most synergies a subset's bit mask holds: one per bit of a [`Mask`], so a hand of up to 64
/// joints (e.g. 8 fingers × 4 joints = 32) sweeps any family but `all`.
pub const MAX_SYNERGIES: usize = Mask::BITS as usize;

/// Bit mask of the first k synergies (nested-forward), k ≤ [`MAX_SYNERGIES`].
pub fn forward_mask(k: usize) -> Mask {
    Mask::MAX.checked_shr((MAX_SYNERGIES - k) as u32).unwrap_or(0)
}

/// Bit mask of the last k of n synergies (nested-backward), k ≤ n ≤ [`MAX_SYNERGIES`].
pub fn backward_mask(n: usize, k: usize) -> Mask {
    forward_mask(k).checked_shl((n - k) as u32).unwrap_or(0)
}

/// Most synergies for which the family `all` (every subset, 2ⁿ − 1 of them) is accepted:
/// 2²⁰ − 1 ≈ 10⁶ subsets per grasp and stiffness point is already hours of solves.
pub const MAX_EVERY_SUBSET: usize = 20;

/// Why a set of subsets cannot be swept.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SubsetError {
    #[error("a hand of {0} joints has {0} synergies; subsets are swept for 1 to {max} synergies", max = MAX_SYNERGIES)]
    TooManySynergies(usize),
    #[error("every subset of {0} synergies is 2^{0} − 1 subsets, too many to sweep (at most {max} synergies for `all`); choose the nested-forward, nested-backward or singles families", max = MAX_EVERY_SUBSET)]
    EverySubsetTooLarge(usize),
}

/// The subsets (bit k = synergy S_{k+1}) of the given families, each once, in increasing order.
pub fn subsets(n: usize, families: &[SubsetFamily]) -> Result<Vec<Mask>, SubsetError> {
    if !(1..=MAX_SYNERGIES).contains(&n) {
        return Err(SubsetError::TooManySynergies(n));
    }
    if n > MAX_EVERY_SUBSET && families.contains(&SubsetFamily::All) {
        return Err(SubsetError::EverySubsetTooLarge(n));
    }
    let mut v: Vec<Mask> = Vec::new();
    for f in families {
        match f {
            SubsetFamily::All => v.extend(1..=forward_mask(n)),
            SubsetFamily::NestedForward => v.extend((1..=n).map(forward_mask)),
            SubsetFamily::NestedBackward => v.extend((1..=n).map(|k| backward_mask(n, k))),
            SubsetFamily::Singles => v.extend((0..n).map(|k| 1 << k)),
        }
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

/// "S1+S3+S4".
pub fn subset_name(mask: Mask) -> String {
    // written digit by digit into one string: the sweep names every row of its tables
    // (millions), where a `format!` per synergy and a join showed in the profiles
    let mut name = String::with_capacity(4 * mask.count_ones() as usize);
    for k in (0..MAX_SYNERGIES).filter(|k| mask & (1 << k) != 0) {
        if !name.is_empty() {
            name.push('+');
        }
        name.push('S');
        let number = k as u8 + 1; // 1..=64: one or two digits
        if number >= 10 {
            name.push(char::from(b'0' + number / 10));
        }
        name.push(char::from(b'0' + number % 10));
    }
    name
}

/// One cost's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostOutcome {
    pub value: Option<f64>,
    pub status: Status,
}

/// Ψ_f, Ψ_τ, Ψ_η of one subset, indexed by [`Cost`]; None where the cost was not asked for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Costs([Option<CostOutcome>; 3]);

impl Costs {
    /// The costs `f` gives for each cost.
    pub fn from_fn(mut f: impl FnMut(Cost) -> Option<CostOutcome>) -> Costs {
        Costs(Cost::ALL.map(&mut f))
    }
    /// Each cost with its outcome, in [`Cost::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Cost, Option<CostOutcome>)> + '_ {
        Cost::ALL.into_iter().zip(self.0)
    }
    /// The outcomes of the costs computed, in [`Cost::ALL`] order.
    pub fn computed(&self) -> impl Iterator<Item = CostOutcome> + '_ {
        self.0.iter().flatten().copied()
    }
}

/// Where a cost sits in [`Costs`]: its place in [`Cost::ALL`].
fn slot(cost: Cost) -> usize {
    match cost {
        Cost::Force => 0,
        Cost::Torque => 1,
        Cost::SynergyTorque => 2,
    }
}

impl std::ops::Index<Cost> for Costs {
    type Output = Option<CostOutcome>;
    fn index(&self, cost: Cost) -> &Option<CostOutcome> {
        &self.0[slot(cost)]
    }
}

impl std::ops::IndexMut<Cost> for Costs {
    fn index_mut(&mut self, cost: Cost) -> &mut Option<CostOutcome> {
        &mut self.0[slot(cost)]
    }
}

/// One subset's results.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetResult {
    pub mask: Mask,
    pub e_s: usize,
    pub force_closure: bool,
    pub margin: Option<f64>,
    pub fc_status: Status,
    /// Ψ_f, Ψ_τ, Ψ_η (None where the cost was not asked for).
    pub costs: Costs,
    /// Interior-point iterations spent on this subset's own solves (0 for results taken
    /// from the full set, from e_s = 0 or from a certified superset): the deterministic
    /// measure of its cost.
    pub iterations: u32,
    /// How many of this subset's own solves the dense solver handed to clarabel (it did not
    /// end them as optimal, infeasible or unbounded); 0 with the clarabel backend.
    pub fallbacks: u32,
}

/// Sweep settings.
#[derive(Debug, Clone)]
pub struct SweepSettings {
    pub costs: Vec<Cost>,
    /// Every normal force ≥ f_min, N.
    pub f_min: f64,
    /// Use the structure above (false: solve every subset independently; for tests).
    pub shortcuts: bool,
    /// Which interior-point solver runs each program, and its stopping rules.
    pub solver: SolverSettings,
}

/// Runs the chosen `masks` for one grasp (its matrices at one stiffness point), with the full
/// synergy matrix `s_full` (n × n). Results come back in `masks` order.
///
/// With shortcuts the subsets go level by level, largest first, each level in parallel in
/// chunks of `CHUNK` whose programs are solved together (see `solve_subsets`): a subset
/// whose superset one synergy larger (among `masks`) is certified not force-closure inherits
/// the certificate, so a result can depend on which other subsets are visited, but only in
/// `iterations` and in a margin that is exactly 0 instead of the solver's value within its
/// tolerance of 0. How the subsets are chunked changes nothing: each program's answer is its
/// own solve's, bit for bit.
pub fn sweep_grasp(
    m: &GraspMatrices,
    cones: &[ContactCone],
    s_full: &Mat<f64>,
    masks: &[Mask],
    settings: &SweepSettings,
) -> Vec<SubsetResult> {
    let n = s_full.ncols();
    if !settings.shortcuts {
        let parts: Vec<Vec<(SubsetResult, bool)>> = masks
            .par_chunks(CHUNK)
            .map(|chunk| {
                let none = vec![false; chunk.len()];
                solve_subsets(m, cones, s_full, chunk, &none, settings, None)
            })
            .collect();
        return parts.into_iter().flatten().map(|r| r.0).collect();
    }
    let full = solve_subsets(
        m,
        cones,
        s_full,
        &[forward_mask(n)],
        &[false],
        settings,
        None,
    )
    .pop()
    .expect("one result per subset");
    let full_certified = full.1;
    let mut out: Vec<Option<SubsetResult>> = vec![None; masks.len()];
    let mut certified: std::collections::HashSet<Mask> = std::collections::HashSet::new();
    for size in (1..=n as u32).rev() {
        let level: Vec<usize> = (0..masks.len())
            .filter(|&i| masks[i].count_ones() == size)
            .collect();
        let parts: Vec<Vec<(SubsetResult, bool)>> = level
            .par_chunks(CHUNK)
            .map(|chunk| {
                let chunk: Vec<Mask> = chunk.iter().map(|&i| masks[i]).collect();
                let inherited: Vec<bool> = chunk
                    .iter()
                    .map(|&mask| {
                        full_certified
                            || (0..n).any(|k| {
                                mask & (1 << k) == 0 && certified.contains(&(mask | 1 << k))
                            })
                    })
                    .collect();
                solve_subsets(
                    m,
                    cones,
                    s_full,
                    &chunk,
                    &inherited,
                    settings,
                    Some(&full.0),
                )
            })
            .collect();
        for (&i, (r, cert)) in level.iter().zip(parts.into_iter().flatten()) {
            if cert {
                certified.insert(r.mask);
            }
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every mask has a size in 1..=n"))
        .collect()
}

/// Subsets solved together: their programs of one kind run in lockstep where they have the
/// same shape (each answer is what it would be alone, so the grouping changes no result).
const CHUNK: usize = 128;

/// Each subset's result, and whether it is certified not force-closure: no admissible force
/// has every normal component positive (the force-closure dual is a Farkas certificate; see
/// [`crate::force::ForceClosure::normal_forces_infeasible`]).
///
/// `inherited[i]`: a superset of `masks[i]` is so certified. The certificate's cone
/// multipliers annihilate the superset's admissible forces, range F_𝒯 ⊇ range F_𝒮, so they
/// annihilate these too: the subset is not force-closure, its margin t* is exactly 0 (t ≤
/// every f_n, not all positive, and f = 0 attains it) and every cost is infeasible — without a
/// solve. `full`: the full set's result, which subsets with e_s = e share (see the module doc).
fn solve_subsets(
    m: &GraspMatrices,
    cones: &[ContactCone],
    s_full: &Mat<f64>,
    masks: &[Mask],
    inherited: &[bool],
    settings: &SweepSettings,
    full: Option<&SubsetResult>,
) -> Vec<(SubsetResult, bool)> {
    let s_mats: Vec<Mat<f64>> = masks
        .iter()
        .map(|&mask| {
            let cols: Vec<usize> = (0..s_full.ncols())
                .filter(|k| mask & (1 << k) != 0)
                .collect();
            Mat::from_fn(s_full.nrows(), cols.len(), |i, j| s_full[(i, cols[j])])
        })
        .collect();
    let settled: Vec<bool> = inherited.iter().map(|&h| settings.shortcuts && h).collect();
    let (bases, e_s) = active_subspaces(m, s_full, masks, &s_mats, &settled);
    let wanted = |c: Cost| settings.costs.contains(&c);
    let infeasible = Some(CostOutcome {
        value: None,
        status: Status::Infeasible,
    });
    // with a shortcut: not force-closure, margin 0, every cost infeasible, no solve
    let trivial: Vec<bool> = (0..masks.len())
        .map(|i| settings.shortcuts && (e_s[i] == 0 || inherited[i]))
        .collect();
    let same_range: Vec<bool> = (0..masks.len())
        .map(|i| settings.shortcuts && e_s[i] == m.e)
        .collect();
    let shared = |i: usize| full.filter(|_| same_range[i]);

    // force closure: the full set's where the range is the same, solved otherwise
    let fc_of: Vec<usize> = (0..masks.len())
        .filter(|&i| !trivial[i] && shared(i).is_none())
        .collect();
    let fc_bases: Vec<&Mat<f64>> = fc_of.iter().map(|&i| &bases[i]).collect();
    let mut fcs = force_closure_many(cones, &fc_bases, m.rank_g, &settings.solver).into_iter();
    let mut out: Vec<SubsetResult> = Vec::with_capacity(masks.len());
    let mut certified_infeasible = vec![false; masks.len()];
    for i in 0..masks.len() {
        let mut r = SubsetResult {
            mask: masks[i],
            e_s: e_s[i],
            force_closure: false,
            margin: Some(0.0),
            fc_status: Status::Optimal,
            costs: Costs::default(),
            iterations: 0,
            fallbacks: 0,
        };
        if trivial[i] {
            r.costs = Costs::from_fn(|c| if wanted(c) { infeasible } else { None });
            certified_infeasible[i] = true;
        } else if let Some(f) = shared(i) {
            (r.force_closure, r.margin, r.fc_status) = (f.force_closure, f.margin, f.fc_status);
        } else {
            let fc = fcs.next().expect("one answer per solved subset");
            r.iterations += fc.iterations;
            r.fallbacks += (fc.backend != settings.solver.backend) as u32;
            // the force-closure dual proves every cost program infeasible (f_n ≥ f_min > 0
            // cannot hold): the status a solve would end with, without the solve
            certified_infeasible[i] = settings.shortcuts
                && fc.normal_forces_infeasible
                && settings.f_min >= CERTIFIED_F_MIN;
            (r.force_closure, r.margin, r.fc_status) = (fc.force_closure, fc.margin, fc.status);
        }
        out.push(r);
    }

    // each cost: the full set's where the range is the same (Ψ_f, Ψ_τ depend on the range
    // only), infeasible where certified, solved otherwise
    let mut to_solve: Vec<Vec<Cost>> = vec![Vec::new(); masks.len()];
    for cost in Cost::ALL {
        if !wanted(cost) {
            continue;
        }
        for i in 0..masks.len() {
            if trivial[i] {
                continue;
            }
            match shared(i) {
                Some(f) if cost != Cost::SynergyTorque => out[i].costs[cost] = f.costs[cost],
                _ if certified_infeasible[i] => out[i].costs[cost] = infeasible,
                _ => to_solve[i].push(cost),
            }
        }
    }
    let solve: Vec<usize> = (0..masks.len()).filter(|&i| !to_solve[i].is_empty()).collect();
    let subsets: Vec<(&Mat<f64>, &Mat<f64>)> = solve.iter().map(|&i| (&s_mats[i], &bases[i])).collect();
    let costs: Vec<Vec<Cost>> = solve.iter().map(|&i| std::mem::take(&mut to_solve[i])).collect();
    let optima = optimal_costs_of(m, &subsets, &costs, cones, settings.f_min, &settings.solver);
    for (&i, optima) in solve.iter().zip(optima) {
        for (cost, o) in optima {
            out[i].iterations += o.iterations;
            out[i].fallbacks += (o.backend != settings.solver.backend) as u32;
            out[i].costs[cost] = Some(CostOutcome {
                value: o.objective,
                status: o.status,
            });
        }
    }
    out.into_iter().zip(certified_infeasible).collect()
}

/// E_s and e_s of each subset (`masks` of `s_full`, their synergy matrices `s_mats`); where
/// `settled` (a superset's certificate decides the subset, which solves nothing), e_s alone
/// and an empty basis.
fn active_subspaces(
    m: &GraspMatrices,
    s_full: &Mat<f64>,
    masks: &[Mask],
    s_mats: &[Mat<f64>],
    settled: &[bool],
) -> (Vec<Mat<f64>>, Vec<usize>) {
    let spill = if settled.contains(&true) { m.null_spill(s_full) } else { Vec::new() };
    s_mats
        .iter()
        .zip(masks)
        .zip(settled)
        .map(|((s, &mask), &settled)| {
            if settled {
                let sum = (0..spill.len()).filter(|k| mask & (1 << k) != 0).map(|k| spill[k]).sum();
                (Mat::zeros(m.c(), 0), m.active_internal_forces_dim(s, sum))
            } else {
                let basis = m.active_internal_forces(s);
                let e_s = basis.ncols();
                (basis, e_s)
            }
        })
        .unzip()
}

/// The minimal force-closure subsets (the antichain: force-closure, with no force-closure
/// proper subset among `results`), in mask order.
///
/// A force-closure subset a has a force-closure proper subset b iff b ⊆ a ∖ {k} for some
/// synergy k of a. Where every mask fits in [`MAX_EVERY_SUBSET`] bits (every sweep of the
/// family `all`), a table over all masks marks those with a force-closure subset (sums over
/// subsets, one bit at a time: 2ᵐ m steps for masks of m bits), and each a looks up its m
/// masks a ∖ {k}; comparing every pair instead took ~1 % of the default sweep's time, on the
/// 32,000 force-closure subsets of a precision grasp. The other families have at most 3n
/// subsets, compared pair by pair. No monotonicity is assumed (a force-closure verdict is a
/// solver's, within its tolerance).
pub fn minimal_force_closure(results: &[SubsetResult]) -> Vec<Mask> {
    let fc: Vec<Mask> = results
        .iter()
        .filter(|r| r.force_closure)
        .map(|r| r.mask)
        .collect();
    let bits = fc.iter().map(|&m| Mask::BITS - m.leading_zeros()).max().unwrap_or(0) as usize;
    if bits > MAX_EVERY_SUBSET {
        return fc
            .iter()
            .copied()
            .filter(|&a| !fc.iter().any(|&b| b != a && b & a == b))
            .collect();
    }
    // with_fc[m]: some force-closure subset of m, m itself included
    let mut with_fc = vec![false; 1 << bits];
    for &m in &fc {
        with_fc[m as usize] = true;
    }
    for k in 0..bits {
        for m in 0..with_fc.len() {
            if m & (1 << k) != 0 && with_fc[m ^ (1 << k)] {
                with_fc[m] = true;
            }
        }
    }
    fc.iter()
        .copied()
        .filter(|&a| !(0..bits).any(|k| a & (1 << k) != 0 && with_fc[(a ^ (1 << k)) as usize]))
        .collect()
}

/// One piece of a sweep's work: every visited subset of the grasp of object `object` (its
/// index in the sweep's object order) at stiffness point `point`. A grasp is not split
/// further: its subsets share the full set's solve and pass certificates from superset to
/// subset (see [`sweep_grasp`]), so a grasp's results depend on all of its subsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct WorkUnit {
    pub point: usize,
    pub object: usize,
}

/// The work units of a sweep, in report order (point, then object): `grasps[p][o]` is
/// (contacts, e) of object o at point p, which the cost estimate needs.
pub fn work_units(grasps: &[Vec<(usize, usize)>]) -> Vec<WorkUnit> {
    grasps
        .iter()
        .enumerate()
        .flat_map(|(point, objects)| {
            (0..objects.len()).map(move |object| WorkUnit { point, object })
        })
        .collect()
}

/// Estimated work of one subset of `size` synergies on a grasp with `contacts` contacts and
/// e = `e`: each program's interior-point iteration costs about (cone rows) × (variables)², the
/// rows growing with the contacts and the variables with e_s ≤ min(size, e).
pub fn subset_cost(contacts: usize, e: usize, size: u32) -> u64 {
    let vars = (size as usize).min(e) as u64 + 1;
    (contacts as u64).max(1) * vars * vars
}

/// Estimated work of each unit.
pub fn unit_costs(units: &[WorkUnit], grasps: &[Vec<(usize, usize)>], masks: &[Mask]) -> Vec<u64> {
    units
        .iter()
        .map(|u| {
            let (c, e) = grasps[u.point][u.object];
            masks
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

    /// The antichain against every pair compared, on force-closure verdicts drawn at random
    /// (not monotone, as a solver's need not be), masks of up to 20 bits (the table) and of
    /// 21 and 64 bits (pair by pair), a duplicate included (and the empty mask where a draw
    /// gives it).
    #[test]
    fn minimal_force_closure_is_every_pair_compared() {
        let mut rng = crate::random::SplitMix64::new(11);
        let result = |mask: Mask, force_closure: bool| SubsetResult {
            mask,
            e_s: 0,
            force_closure,
            margin: None,
            fc_status: Status::Optimal,
            costs: Costs::default(),
            iterations: 0,
            fallbacks: 0,
        };
        for (bits, count, p_fc) in [(1, 3, 50), (4, 15, 30), (10, 600, 5), (10, 600, 60), (15, 3000, 10), (20, 400, 50), (21, 300, 30), (64, 200, 40)] {
            let mut results: Vec<SubsetResult> = (0..count)
                .map(|_| {
                    // ten low bits (so that masks hold one another) and, half the time, the top one
                    let top = if bits > 10 && rng.below(2) == 0 { 1 << (bits - 1) } else { 0 };
                    let mask = rng.below(1 << bits.min(10)) | top;
                    result(mask, rng.below(100) < p_fc)
                })
                .collect();
            results.push(result(results[0].mask, results[0].force_closure));
            let fc: Vec<Mask> = results.iter().filter(|r| r.force_closure).map(|r| r.mask).collect();
            let want: Vec<Mask> = fc.iter().copied().filter(|&a| !fc.iter().any(|&b| b != a && b & a == b)).collect();
            assert_eq!(minimal_force_closure(&results), want, "{bits} bits, {count} masks");
            if count >= 15 {
                assert!(!want.is_empty() && want.len() < fc.len(), "{bits} bits: some force-closure masks are not minimal");
            }
        }
        // every subset of 15 force-closure from size 3 on: the 455 triples
        let all: Vec<SubsetResult> = (1..1 << 15).map(|m: Mask| result(m, m.count_ones() >= 3)).collect();
        let anti = minimal_force_closure(&all);
        assert_eq!(anti.len(), 455);
        assert!(anti.iter().all(|m| m.count_ones() == 3));
    }

    #[test]
    fn more_synergies_than_a_mask_holds_or_every_subset_of_too_many_is_an_error_not_a_panic() {
        assert_eq!(subsets(65, &[SubsetFamily::NestedForward]), Err(SubsetError::TooManySynergies(65)));
        assert_eq!(subsets(0, &[SubsetFamily::Singles]), Err(SubsetError::TooManySynergies(0)));
        assert_eq!(subsets(21, &[SubsetFamily::All]), Err(SubsetError::EverySubsetTooLarge(21)));
        for n in [31, 32, 63, 64] {
            let family = [SubsetFamily::NestedForward, SubsetFamily::NestedBackward, SubsetFamily::Singles];
            let masks = subsets(n, &family).unwrap();
            // n nested-forward, n nested-backward, n singles; shared: the full set, S1, Sn
            assert_eq!(masks.len(), 3 * n - 3, "n = {n}");
            let full = masks.iter().copied().max().unwrap();
            assert_eq!(full.count_ones() as usize, n);
            assert_eq!(full, (0..n).fold(0, |m, k| m | 1 << k));
            for k in 1..=n {
                let fwd = forward_mask(k);
                let bwd = backward_mask(n, k);
                assert_eq!(fwd.count_ones() as usize, k);
                assert_eq!(fwd.trailing_zeros(), 0);
                assert_eq!(bwd.count_ones() as usize, k);
                assert_eq!(bwd.leading_zeros() as usize, MAX_SYNERGIES - n);
                assert!(masks.contains(&fwd) && masks.contains(&bwd));
            }
            assert_eq!(subset_name(backward_mask(n, 1)), format!("S{n}"));
        }
        assert_eq!(subsets(20, &[SubsetFamily::All]).unwrap().len(), (1 << 20) - 1);
    }

    #[test]
    fn subset_names_spell_each_synergy_of_the_mask_in_order() {
        assert_eq!(subset_name(0), "");
        assert_eq!(subset_name(1), "S1");
        assert_eq!(subset_name(0b1101), "S1+S3+S4");
        assert_eq!(subset_name(1 << 9 | 1 << 10), "S10+S11");
        assert_eq!(subset_name(1 << 63), "S64");
        // against the plain spelling: every synergy formatted and joined
        let plain = |mask: Mask| {
            (0..MAX_SYNERGIES).filter(|k| mask & (1 << k) != 0).map(|k| format!("S{}", k + 1)).collect::<Vec<_>>().join("+")
        };
        for mask in (1..=forward_mask(15)).chain([Mask::MAX, 0xdead_beef_0000_f00d]) {
            assert_eq!(subset_name(mask), plain(mask), "mask {mask:#x}");
        }
    }

    #[test]
    fn shards_balance_by_cost_and_cover_every_unit_once() {
        // 3 points × 19 objects of varied size, all 2^15 − 1 subsets
        let grasps: Vec<Vec<(usize, usize)>> = (0..3)
            .map(|p| (0..19).map(|o| (3 + o % 9, (3 + o + p).min(15))).collect())
            .collect();
        let masks = subsets(15, &[SubsetFamily::All]).unwrap();
        let units = work_units(&grasps);
        assert_eq!(units.len(), 3 * 19);
        assert!(units
            .windows(2)
            .all(|w| (w[0].point, w[0].object) < (w[1].point, w[1].object)));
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
