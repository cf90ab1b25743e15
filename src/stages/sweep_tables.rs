//! The sweep's tables: `subsets.parquet` and `summary.parquet` written from the grasps'
//! results and read back (the shard merge, checkpoints, the report).

use crate::report::{Column, Strings, Table};

use super::columns::{status, sweep as C};

use crate::grasp::Cost;
use crate::sweep::{minimal_force_closure, subset_name, Costs, SubsetResult};
use crate::force::Status;

/// Results of one (object, stiffness point).
#[derive(Debug, Clone)]
pub struct GraspSweep {
    pub object: String,
    pub k_ss: f64,
    pub k_stru: f64,
    pub results: Vec<SubsetResult>,
}

/// A sharded sweep's parts, gathered and checked against the sweep's plan.
pub struct Merged {
    /// The grasps' results, in report order.
    pub sweeps: Vec<GraspSweep>,
    /// How many parts they came from.
    pub parts: usize,
    /// Solves the dense solver handed to clarabel, over every part (their manifests' counts).
    pub fallbacks: u64,
}

/// Solves the dense solver handed to clarabel, over every subset of `sweeps`.
pub fn count_fallbacks(sweeps: &[GraspSweep]) -> u64 {
    sweeps
        .iter()
        .flat_map(|s| &s.results)
        .map(|r| r.fallbacks as u64)
        .sum()
}

/// Every solve of `sweeps` counted by status (in [`Status::ALL`] order): each subset's
/// force-closure program and each cost asked for.
pub fn status_counts(sweeps: &[GraspSweep]) -> [u64; Status::ALL.len()] {
    let mut counts = [0u64; Status::ALL.len()];
    let mut count = |st: Status| {
        if let Some(k) = Status::ALL.iter().position(|&s| s == st) {
            counts[k] += 1;
        }
    };
    for r in sweeps.iter().flat_map(|s| &s.results) {
        count(r.fc_status);
        for c in r.costs.computed() {
            count(c.status);
        }
    }
    counts
}

/// `subsets.parquet`: one row per (object, k_ss, k_stru, subset). Columns in `reports/README.md`.
pub fn subsets_table(sweeps: &[GraspSweep], n: usize) -> Table {
    let rows: usize = sweeps.iter().map(|s| s.results.len()).sum();
    // string columns coded as they are filled: a String or &str per row would take more
    // memory than the whole table
    let (mut object, mut name, mut fc_status) = (Strings::default(), Strings::default(), Strings::default());
    let mut st: [Strings; 3] = Default::default();
    let (mut kss, mut kst) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut mask, mut size, mut e_s) = (Vec::with_capacity(rows), Vec::with_capacity(rows), Vec::with_capacity(rows));
    let (mut fc, mut margin) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    let mut val: [Vec<Option<f64>>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let (mut fwd, mut bwd, mut single) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
    );
    let mut iterations: Vec<u32> = Vec::with_capacity(rows);
    let mut fallbacks: Vec<u32> = Vec::with_capacity(rows);
    for s in sweeps {
        for r in &s.results {
            object.push(Some(&s.object));
            kss.push(s.k_ss);
            kst.push(s.k_stru);
            mask.push(r.mask);
            name.push(Some(&subset_name(r.mask)));
            let k = r.mask.count_ones();
            size.push(k);
            e_s.push(r.e_s as u32);
            fc.push(r.force_closure);
            margin.push(r.margin);
            fc_status.push(Some(status::name(r.fc_status)));
            // columns in Cost::ALL order, as C::COSTS names them
            for (i, (_, c)) in r.costs.iter().enumerate() {
                val[i].push(c.and_then(|c| c.value));
                st[i].push(Some(c.map(|c| status::name(c.status)).unwrap_or(status::NOT_COMPUTED)));
            }
            fwd.push(r.mask == crate::sweep::forward_mask(k as usize));
            bwd.push(r.mask == crate::sweep::backward_mask(n, k as usize));
            single.push(k == 1);
            iterations.push(r.iterations);
            fallbacks.push(r.fallbacks);
        }
    }
    let [v0, v1, v2] = val;
    let [s0, s1, s2] = st;
    let cols = vec![
        Column::new(C::OBJECT, object),
        Column::new(C::K_SS, kss),
        Column::new(C::K_STRU, kst),
        Column::new(C::MASK, mask),
        Column::new(C::SYNERGIES, name),
        Column::new(C::SIZE, size),
        Column::new(C::E_S, e_s),
        Column::new(C::FORCE_CLOSURE, fc),
        Column::new(C::FC_MARGIN, margin),
        Column::new(C::FC_STATUS, fc_status),
        Column::new(C::COSTS[0].0, v0),
        Column::new(C::COSTS[0].1, s0),
        Column::new(C::COSTS[1].0, v1),
        Column::new(C::COSTS[1].1, s1),
        Column::new(C::COSTS[2].0, v2),
        Column::new(C::COSTS[2].1, s2),
        Column::new(C::NESTED_FORWARD, fwd),
        Column::new(C::NESTED_BACKWARD, bwd),
        Column::new(C::SINGLE, single),
        Column::new(C::ITERATIONS, iterations),
        Column::new(C::FALLBACKS, fallbacks),
    ];
    Table::new(rows, cols)
}

/// `summary.parquet`: per (object, k_ss, k_stru, subset size) over the visited subsets.
pub fn summary_table(sweeps: &[GraspSweep], n: usize) -> Table {
    let mut object = Vec::new();
    let (mut kss, mut kst, mut size, mut count, mut nfc) = (vec![], vec![], vec![], vec![], vec![]);
    let mut best: [Vec<Option<f64>>; 3] = Default::default();
    let (mut min_size, mut minimal) = (Vec::<Option<u32>>::new(), Vec::<String>::new());
    for s in sweeps {
        let anti = minimal_force_closure(&s.results);
        let smallest = s
            .results
            .iter()
            .filter(|r| r.force_closure)
            .map(|r| r.mask.count_ones())
            .min();
        let anti_names = anti
            .iter()
            .map(|&m| subset_name(m))
            .collect::<Vec<_>>()
            .join("; ");
        for k in 1..=n as u32 {
            let of_size: Vec<&SubsetResult> = s
                .results
                .iter()
                .filter(|r| r.mask.count_ones() == k)
                .collect();
            if of_size.is_empty() {
                continue;
            }
            object.push(s.object.clone());
            kss.push(s.k_ss);
            kst.push(s.k_stru);
            size.push(k);
            count.push(of_size.len() as u32);
            nfc.push(of_size.iter().filter(|r| r.force_closure).count() as u32);
            for (b, cost) in best.iter_mut().zip(Cost::ALL) {
                b.push(
                    of_size
                        .iter()
                        .filter_map(|r| r.costs[cost].and_then(|c| c.value))
                        .reduce(f64::min),
                );
            }
            min_size.push(smallest);
            minimal.push(anti_names.clone());
        }
    }
    let rows = object.len();
    let [b0, b1, b2] = best;
    let cols = vec![
        Column::new(C::OBJECT, object),
        Column::new(C::K_SS, kss),
        Column::new(C::K_STRU, kst),
        Column::new(C::SIZE, size),
        Column::new("n_subsets", count),
        Column::new("n_force_closure", nfc),
        Column::new("best_psi_f_N", b0),
        Column::new("best_psi_tau_Nmm", b1),
        Column::new("best_psi_eta_Nmm", b2),
        Column::new(C::MIN_FORCE_CLOSURE_SIZE, min_size),
        Column::new("minimal_force_closure_subsets", minimal),
    ];
    Table::new(rows, cols)
}

/// One row of a `subsets.parquet`-shaped table read back: which grasp, and its result.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    pub object: String,
    pub k_ss: f64,
    pub k_stru: f64,
    pub result: SubsetResult,
}

/// Reads a table written by [`subsets_table`] back into results (exactly: every value is
/// stored as it was computed): the one reader of a sweep's results, for the parts of a
/// sharded sweep and for its checkpoints.
pub fn read_results(path: &std::path::Path) -> crate::Result<Vec<ResultRow>> {
    use crate::force::Status;
    use crate::sweep::CostOutcome;
    let df = crate::report::read_parquet(path)?;
    let bad = |m: crate::Cause| crate::Error::parquet(path, m);
    let col = |name: &str| df.column(name).map_err(|e| bad(e.into()));
    let object = col(C::OBJECT)?.str().map_err(|e| bad(e.into()))?;
    let kss = col(C::K_SS)?
        .f64()
        .map_err(|e| bad(e.into()))?;
    let kst = col(C::K_STRU)?
        .f64()
        .map_err(|e| bad(e.into()))?;
    let mask = col(C::MASK)?.u64().map_err(|e| bad(e.into()))?;
    let e_s = col(C::E_S)?.u32().map_err(|e| bad(e.into()))?;
    let fc = col(C::FORCE_CLOSURE)?
        .bool()
        .map_err(|e| bad(e.into()))?;
    let margin = col(C::FC_MARGIN)?.f64().map_err(|e| bad(e.into()))?;
    let fc_status = col(C::FC_STATUS)?.str().map_err(|e| bad(e.into()))?;
    let iterations = col(C::ITERATIONS)?.u32().map_err(|e| bad(e.into()))?;
    let fallbacks = col(C::FALLBACKS)?.u32().map_err(|e| bad(e.into()))?;
    let names = C::COSTS;
    let mut values = Vec::new();
    let mut statuses = Vec::new();
    for (v, s) in names {
        values.push(col(v)?.f64().map_err(|e| bad(e.into()))?);
        statuses.push(col(s)?.str().map_err(|e| bad(e.into()))?);
    }
    let status = |s: Option<&str>, row: usize, field: &str| -> crate::Result<Status> {
        let s = s.unwrap_or("");
        status::parse(s).ok_or_else(|| bad(format!("row {row}: {field}: unknown status `{s}`").into()))
    };
    let mut rows = Vec::with_capacity(df.height());
    for i in 0..df.height() {
        let missing = |field: &str| bad(format!("row {i}: {field} is null").into());
        let mut costs = Costs::default();
        for (k, cost) in Cost::ALL.into_iter().enumerate() {
            let st = statuses[k].get(i);
            if st != Some(status::NOT_COMPUTED) {
                costs[cost] = Some(CostOutcome {
                    value: values[k].get(i),
                    status: status(st, i, names[k].1)?,
                });
            }
        }
        rows.push(ResultRow {
            object: object.get(i).ok_or_else(|| missing(C::OBJECT))?.to_string(),
            k_ss: kss.get(i).ok_or_else(|| missing(C::K_SS))?,
            k_stru: kst.get(i).ok_or_else(|| missing(C::K_STRU))?,
            result: SubsetResult {
                mask: mask.get(i).ok_or_else(|| missing(C::MASK))?,
                e_s: e_s.get(i).ok_or_else(|| missing(C::E_S))? as usize,
                force_closure: fc.get(i).ok_or_else(|| missing(C::FORCE_CLOSURE))?,
                margin: margin.get(i),
                fc_status: status(fc_status.get(i), i, C::FC_STATUS)?,
                costs,
                iterations: iterations.get(i).ok_or_else(|| missing(C::ITERATIONS))?,
                fallbacks: fallbacks.get(i).ok_or_else(|| missing(C::FALLBACKS))?,
            },
        });
    }
    Ok(rows)
}
