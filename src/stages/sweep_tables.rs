//! The sweep's tables: `subsets.parquet` and `summary.parquet` written from the grasps'
//! results and read back (the shard merge, checkpoints, the report).

use crate::report::{Column, Output, Strings, Table, TableStream, ROW_GROUP_ROWS};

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
    let mut t = SubsetsTable::with_rows(sweeps.iter().map(|s| s.results.len()).sum());
    for s in sweeps {
        t.push(s, n);
    }
    t.finish()
}

/// [`subsets_table`] filled grasp by grasp, so that a caller can let each grasp's results go
/// once they are in the table. String columns are coded as they are filled: a String or &str
/// per row would take more memory than the whole table.
pub struct SubsetsTable {
    rows: usize,
    object: Strings,
    name: Strings,
    fc_status: Strings,
    cost_status: [Strings; 3],
    k_ss: Vec<f64>,
    k_stru: Vec<f64>,
    mask: Vec<u64>,
    size: Vec<u32>,
    e_s: Vec<u32>,
    fc: Vec<bool>,
    margin: Vec<Option<f64>>,
    cost_value: [Vec<Option<f64>>; 3],
    forward: Vec<bool>,
    backward: Vec<bool>,
    single: Vec<bool>,
    iterations: Vec<u32>,
    fallbacks: Vec<u32>,
}

impl SubsetsTable {
    /// An empty table with room for `rows` rows.
    pub fn with_rows(rows: usize) -> SubsetsTable {
        SubsetsTable {
            rows: 0,
            object: Strings::default(),
            name: Strings::default(),
            fc_status: Strings::default(),
            cost_status: Default::default(),
            k_ss: Vec::with_capacity(rows),
            k_stru: Vec::with_capacity(rows),
            mask: Vec::with_capacity(rows),
            size: Vec::with_capacity(rows),
            e_s: Vec::with_capacity(rows),
            fc: Vec::with_capacity(rows),
            margin: Vec::with_capacity(rows),
            cost_value: std::array::from_fn(|_| Vec::with_capacity(rows)),
            forward: Vec::with_capacity(rows),
            backward: Vec::with_capacity(rows),
            single: Vec::with_capacity(rows),
            iterations: Vec::with_capacity(rows),
            fallbacks: Vec::with_capacity(rows),
        }
    }

    /// Appends the rows of one grasp (`n`: columns of the full synergy matrix).
    pub fn push(&mut self, s: &GraspSweep, n: usize) {
        self.push_range(s, n, 0..s.results.len());
    }

    /// Appends rows `range` of one grasp.
    pub fn push_range(&mut self, s: &GraspSweep, n: usize, range: std::ops::Range<usize>) {
        for r in &s.results[range] {
            self.rows += 1;
            self.object.push(Some(&s.object));
            self.k_ss.push(s.k_ss);
            self.k_stru.push(s.k_stru);
            self.mask.push(r.mask);
            self.name.push_keyed(r.mask, || subset_name(r.mask));
            let k = r.mask.count_ones();
            self.size.push(k);
            self.e_s.push(r.e_s as u32);
            self.fc.push(r.force_closure);
            self.margin.push(r.margin);
            self.fc_status.push(Some(status::name(r.fc_status)));
            // columns in Cost::ALL order, as C::COSTS names them
            for (i, (_, c)) in r.costs.iter().enumerate() {
                self.cost_value[i].push(c.and_then(|c| c.value));
                self.cost_status[i].push(Some(c.map(|c| status::name(c.status)).unwrap_or(status::NOT_COMPUTED)));
            }
            self.forward.push(r.mask == crate::sweep::forward_mask(k as usize));
            self.backward.push(r.mask == crate::sweep::backward_mask(n, k as usize));
            self.single.push(k == 1);
            self.iterations.push(r.iterations);
            self.fallbacks.push(r.fallbacks);
        }
    }

    /// The table of every row pushed.
    pub fn finish(self) -> Table {
        let [v0, v1, v2] = self.cost_value;
        let [s0, s1, s2] = self.cost_status;
        let cols = vec![
            Column::new(C::OBJECT, self.object),
            Column::new(C::K_SS, self.k_ss),
            Column::new(C::K_STRU, self.k_stru),
            Column::new(C::MASK, self.mask),
            Column::new(C::SYNERGIES, self.name),
            Column::new(C::SIZE, self.size),
            Column::new(C::E_S, self.e_s),
            Column::new(C::FORCE_CLOSURE, self.fc),
            Column::new(C::FC_MARGIN, self.margin),
            Column::new(C::FC_STATUS, self.fc_status),
            Column::new(C::COSTS[0].0, v0),
            Column::new(C::COSTS[0].1, s0),
            Column::new(C::COSTS[1].0, v1),
            Column::new(C::COSTS[1].1, s1),
            Column::new(C::COSTS[2].0, v2),
            Column::new(C::COSTS[2].1, s2),
            Column::new(C::NESTED_FORWARD, self.forward),
            Column::new(C::NESTED_BACKWARD, self.backward),
            Column::new(C::SINGLE, self.single),
            Column::new(C::ITERATIONS, self.iterations),
            Column::new(C::FALLBACKS, self.fallbacks),
        ];
        Table::new(self.rows, cols)
    }
}

/// `subsets.parquet` written as the sweep goes: each grasp's rows join a buffer, and every
/// [`ROW_GROUP_ROWS`] rows leave it as a row group of the file, so the file is the one
/// [`subsets_table`] of every grasp gives, byte for byte, while only one group's rows are held
/// (a grasp whose rows straddle two groups is cut between them).
pub struct SubsetsStream {
    stream: TableStream,
    buffer: SubsetsTable,
    /// Rows a buffer is made room for: a group's, or all there will be when fewer.
    room: usize,
    n: usize,
    written: usize,
}

impl SubsetsStream {
    /// A stream to `path` of about `rows` rows (`n`: columns of the full synergy matrix).
    pub fn create(path: std::path::PathBuf, n: usize, rows: usize) -> crate::Result<SubsetsStream> {
        let room = rows.min(ROW_GROUP_ROWS);
        Ok(SubsetsStream { stream: TableStream::create(path)?, buffer: SubsetsTable::with_rows(room), room, n, written: 0 })
    }

    /// Appends one grasp's rows, writing each row group as it fills.
    pub fn push(&mut self, s: &GraspSweep) -> crate::Result<()> {
        let mut from = 0;
        while from < s.results.len() {
            let to = (from + ROW_GROUP_ROWS - self.buffer.rows).min(s.results.len());
            self.buffer.push_range(s, self.n, from..to);
            from = to;
            if self.buffer.rows == ROW_GROUP_ROWS {
                self.flush()?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> crate::Result<()> {
        let t = std::mem::replace(&mut self.buffer, SubsetsTable::with_rows(0)).finish();
        self.stream.write_group(&t, 0..t.height())?;
        self.written += t.height();
        // the next buffer's room taken once this group's is given back, so that the
        // allocator can hand the same memory over rather than hold two groups' worth
        drop(t);
        self.buffer = SubsetsTable::with_rows(self.room);
        Ok(())
    }

    /// The last group (the rows left; the empty table when there were no rows at all), and the
    /// file staged as the output.
    pub fn finish(mut self) -> crate::Result<Output> {
        if self.buffer.rows > 0 || self.written == 0 {
            self.flush()?;
        }
        let n = self.n;
        self.stream.finish(|| subsets_table(&[], n))
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{write_temp, Output};
    use crate::sweep::CostOutcome;

    /// Grasps of `sizes` rows each, values varied per row (some costs not computed).
    fn grasps(sizes: &[usize]) -> Vec<GraspSweep> {
        sizes
            .iter()
            .enumerate()
            .map(|(g, &rows)| GraspSweep {
                object: format!("object{g}"),
                k_ss: 100.0,
                k_stru: 1.0 + g as f64,
                results: (0..rows)
                    .map(|i| SubsetResult {
                        mask: (i % 32767) as u64 + 1,
                        e_s: i % 7,
                        force_closure: i % 3 == 0,
                        margin: (i % 5 != 0).then_some(i as f64 * 1e-3),
                        fc_status: if i % 11 == 0 { Status::Infeasible } else { Status::Optimal },
                        costs: Costs::from_fn(|c| (i % 4 != 0 || c == Cost::Force).then(|| CostOutcome { value: Some(i as f64 + 0.5), status: Status::Optimal })),
                        iterations: (i % 40) as u32,
                        fallbacks: u32::from(i % 1000 == 0),
                    })
                    .collect(),
            })
            .collect()
    }

    /// The streamed file, grasp by grasp, is the whole table written at once, byte for byte:
    /// over a row group's end that falls inside a grasp, at an exact multiple, and with none.
    #[test]
    fn subsets_streamed_grasp_by_grasp_are_the_whole_table_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let g = ROW_GROUP_ROWS;
        for (case, sizes) in [("straddling", vec![g / 2, g / 2 + 1000, 5]), ("exact", vec![g / 4; 4]), ("small", vec![3, 2]), ("none", vec![])] {
            let sweeps = grasps(&sizes);
            let whole = dir.path().join(format!("{case}-whole.parquet"));
            let mut out = Output::table(whole.clone(), subsets_table(&sweeps, 15));
            let a = std::fs::read(write_temp(&mut out).unwrap()).unwrap();
            let path = dir.path().join(format!("{case}.parquet"));
            let mut s = SubsetsStream::create(path, 15, sizes.iter().sum()).unwrap();
            for sw in &sweeps {
                s.push(sw).unwrap();
            }
            let mut out = s.finish().unwrap();
            let b = std::fs::read(write_temp(&mut out).unwrap()).unwrap();
            assert!(a == b, "{case}: the streamed file differs ({} vs {} bytes)", b.len(), a.len());
        }
        // a stream dropped before its end leaves no temporary file behind
        let s = SubsetsStream::create(dir.path().join("dropped.parquet"), 15, 10).unwrap();
        drop(s);
        let mut left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.contains("dropped")).collect();
        left.sort();
        assert!(left.is_empty(), "{left:?}");
    }
}
