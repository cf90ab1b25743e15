//! What the page shows of `subsets.parquet`, gathered a batch of rows at a time so that the
//! report stage never holds the table (1.87 M rows in the default run): the rows it draws
//! (nested-forward and single subsets), the stiffness points, and the solve statistics over
//! every row (counts by status, the first solves that did not end cleanly, the slowest).

use std::collections::BTreeMap;

use super::columns::{status, sweep as C};
use super::figures::bad;
use crate::force::Status;
use crate::sweep::subset_name;
use crate::report::table::{StrCells, Table};

/// Solves listed on the page that ended other than optimal or infeasible.
pub const FAILED_LISTED: usize = 50;
/// Subsets listed on the page as the slowest.
pub const SLOWEST_LISTED: usize = 10;

/// The rows the page draws, in table order: nested-forward or single subsets.
#[derive(Debug, Default)]
pub struct Drawn {
    pub obj: Vec<String>,
    /// k_ss, k_stru (NaN where null, which no point equals).
    pub kss: Vec<f64>,
    pub kst: Vec<f64>,
    pub size: Vec<Option<u32>>,
    pub fwd: Vec<bool>,
    pub single: Vec<bool>,
    pub fc: Vec<bool>,
    pub name: Vec<String>,
    pub psi_f: Vec<Option<f64>>,
    pub psi_eta: Vec<Option<f64>>,
}

/// A subset row named on the page: object, stiffness point, subset.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveRow {
    pub obj: String,
    pub kss: f64,
    pub kst: f64,
    pub name: String,
}

#[derive(Debug, Default)]
pub struct SubsetDigest {
    pub drawn: Drawn,
    /// The stiffness points, in table order.
    pub points: Vec<(f64, f64)>,
    /// Each object's drawn rows (indices into `drawn`), in table order.
    pub rows_by_object: BTreeMap<String, Vec<usize>>,
    /// Rows of the whole table.
    pub total: usize,
    /// Solves by status over every row (force closure and each cost), not-computed left out.
    pub by_status: BTreeMap<String, usize>,
    /// The first solves that ended other than optimal or infeasible (row, problem, status),
    /// in table order, force closure before the costs within a row.
    pub failed: Vec<(SolveRow, &'static str, String)>,
    /// Rows with at least one such solve.
    pub failed_rows: usize,
    /// The most interior-point iterations first, ties in table order: (iterations, row index,
    /// row).
    pub slowest: Vec<(u32, usize, SolveRow)>,
}

/// The columns of `subsets.parquet` the digest reads.
pub const SUBSET_COLUMNS: [&str; 15] = [
    C::OBJECT,
    C::K_SS,
    C::K_STRU,
    C::SIZE,
    C::NESTED_FORWARD,
    C::SINGLE,
    C::FORCE_CLOSURE,
    // the mask, not the subset's name: the sweep writes the name as `subset_name(mask)`, and
    // ~32,000 distinct names per grasp made their column the slowest to read
    C::MASK,
    C::COSTS[0].0,
    C::COSTS[2].0,
    C::ITERATIONS,
    C::FC_STATUS,
    C::COSTS[0].1,
    C::COSTS[1].1,
    C::COSTS[2].1,
];

impl SubsetDigest {
    /// Adds the rows of `t`, the next rows of the table.
    pub fn add(&mut self, t: &Table) -> crate::Result<()> {
        let cells = |c: &str| t.column(c).and_then(|x| x.str()).map_err(|e| bad(c, e));
        let numbers = |c: &str| t.column(c).and_then(|x| x.f64()).map_err(|e| bad(c, e));
        let counts = |c: &str| t.column(c).and_then(|x| x.u32()).map_err(|e| bad(c, e));
        let flags = |c: &str| t.column(c).and_then(|x| x.bool()).map_err(|e| bad(c, e));
        let obj = cells(C::OBJECT)?;
        let mask = t.column(C::MASK).and_then(|x| x.u64()).map_err(|e| bad(C::MASK, e))?;
        let name = |i: usize| mask.get(i).map(subset_name).unwrap_or_default();
        let (kss, kst, psi_f, psi_eta) = (numbers(C::K_SS)?, numbers(C::K_STRU)?, numbers(C::COSTS[0].0)?, numbers(C::COSTS[2].0)?);
        let (size, iters) = (counts(C::SIZE)?, counts(C::ITERATIONS)?);
        let (fwd, single, fc) = (flags(C::NESTED_FORWARD)?, flags(C::SINGLE)?, flags(C::FORCE_CLOSURE)?);
        let statuses: [(&'static str, StrCells); 4] = [
            ("force closure", cells(C::FC_STATUS)?),
            ("Ψ_f", cells(C::COSTS[0].1)?),
            ("Ψ_τ", cells(C::COSTS[1].1)?),
            ("Ψ_η", cells(C::COSTS[2].1)?),
        ];
        let clean = [status::name(Status::Optimal), status::name(Status::Infeasible), status::NOT_COMPUTED];
        let row = |i: usize| SolveRow {
            obj: obj[i].to_string(),
            kss: kss.get(i).unwrap_or(f64::NAN),
            kst: kst.get(i).unwrap_or(f64::NAN),
            name: name(i),
        };
        // each status column judged once per distinct status, not once per row: its rows
        // counted by their place in the column's dictionary, and whether each status is clean
        let is_clean = statuses.each_ref().map(|(_, st)| st.dict().iter().map(|s| clean.contains(&s.as_str())).collect::<Vec<bool>>());
        let mut counts = statuses.each_ref().map(|(_, st)| vec![0usize; st.dict().len()]);
        for i in 0..t.height() {
            let index = self.total + i;
            let p = (kss.get(i).unwrap_or(f64::NAN), kst.get(i).unwrap_or(f64::NAN));
            if !self.points.contains(&p) {
                self.points.push(p);
            }
            let mut failed_here = false;
            for (k, (what, st)) in statuses.iter().enumerate() {
                let code = st.place(i);
                if let Some(c) = code {
                    counts[k][c] += 1;
                }
                // (a null status is "": not clean)
                if !code.is_some_and(|c| is_clean[k][c]) {
                    failed_here = true;
                    if self.failed.len() < FAILED_LISTED {
                        self.failed.push((row(i), *what, st.get(i).unwrap_or_default().to_string()));
                    }
                }
            }
            self.failed_rows += usize::from(failed_here);
            let n = iters.get(i).unwrap_or(0);
            if self.slowest.len() < SLOWEST_LISTED || self.slowest.last().is_some_and(|s| n > s.0) {
                self.slowest.push((n, index, row(i)));
                self.slowest.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
                self.slowest.truncate(SLOWEST_LISTED);
            }
            let (f, s) = (fwd.get(i).unwrap_or(false), single.get(i).unwrap_or(false));
            if f || s {
                let d = &mut self.drawn;
                self.rows_by_object.entry(obj[i].to_string()).or_default().push(d.obj.len());
                d.obj.push(obj[i].to_string());
                d.kss.push(p.0);
                d.kst.push(p.1);
                d.size.push(size.get(i));
                d.fwd.push(f);
                d.single.push(s);
                d.fc.push(fc.get(i).unwrap_or(false));
                d.name.push(name(i));
                d.psi_f.push(psi_f.get(i));
                d.psi_eta.push(psi_eta.get(i));
            }
        }
        for ((_, st), counts) in statuses.iter().zip(&counts) {
            for (s, &n) in st.dict().iter().zip(counts) {
                if n > 0 && s != status::NOT_COMPUTED {
                    *self.by_status.entry(s.clone()).or_default() += n;
                }
            }
        }
        self.total += t.height();
        Ok(())
    }

    /// The drawn rows of object `o`, in table order.
    pub fn rows_of<'b>(&'b self, o: &str) -> impl Iterator<Item = usize> + 'b {
        self.rows_by_object.get(o).map(|v| v.as_slice()).unwrap_or(&[]).iter().copied()
    }
}

/// The digest of a `subsets.parquet` file, read a batch of rows at a time.
pub fn read_subset_digest(path: &std::path::Path) -> crate::Result<SubsetDigest> {
    let mut d = SubsetDigest::default();
    crate::report::read_parquet_batches(path, &SUBSET_COLUMNS, |t| d.add(&t))?;
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{commit, read_parquet, write_temp, Column, Output};

    /// A subsets-shaped table of `n` rows: 3 objects, 2 stiffness points, statuses and
    /// iterations from a seeded stream (some not clean, many ties in iterations).
    fn table(n: usize) -> Table {
        let mut rng = crate::random::SplitMix64::new(7);
        let mut pick = |k: u64| rng.below(k);
        let statuses = ["optimal", "infeasible", "not-computed", "almost-optimal", "max-iterations"];
        let status = |p: &mut dyn FnMut(u64) -> u64| {
            let r = p(100);
            // and a null now and then (not clean: listed as "")
            (r < 99).then(|| statuses[if r < 60 { 0 } else if r < 90 { 1 } else if r < 97 { 2 } else if r < 98 { 3 } else { 4 }].to_string())
        };
        let (mut cols, mut fc_s, mut f_s, mut t_s, mut e_s) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut kss, mut fwd, mut single, mut iters, mut psi) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            kss.push(if (i / 7) % 2 == 0 { 100.0 } else { 10.0 });
            fwd.push(pick(50) == 0);
            single.push(pick(40) == 0);
            iters.push(pick(30) as u32);
            psi.push((pick(4) != 0).then(|| i as f64 * 0.5));
            fc_s.push(status(&mut pick));
            f_s.push(status(&mut pick));
            t_s.push(status(&mut pick));
            e_s.push(status(&mut pick));
        }
        cols.push(Column::new(C::OBJECT, (0..n).map(|i| Some(format!("o{}", i / 40_000))).collect::<Vec<_>>()));
        cols.push(Column::new(C::K_SS, kss));
        cols.push(Column::new(C::K_STRU, vec![1.0; n]));
        cols.push(Column::new(C::SIZE, (0..n).map(|i| (i % 15 + 1) as u32).collect::<Vec<u32>>()));
        cols.push(Column::new(C::NESTED_FORWARD, fwd));
        cols.push(Column::new(C::SINGLE, single));
        cols.push(Column::new(C::FORCE_CLOSURE, (0..n).map(|i| i % 3 == 0).collect::<Vec<bool>>()));
        // the digest reads the mask and names it; the name column as the sweep writes it, by hand
        let masks: Vec<u64> = (0..n).map(|i| (i as u64 * 2_654_435_761) % 32_767 + 1).collect();
        let names = masks.iter().map(|&m| {
            let parts: Vec<String> = (0..15).filter(|k| m >> k & 1 == 1).map(|k| format!("S{}", k + 1)).collect();
            Some(parts.join("+"))
        });
        cols.push(Column::new(C::SYNERGIES, names.collect::<Vec<_>>()));
        cols.push(Column::new(C::MASK, masks));
        cols.push(Column::new(C::COSTS[0].0, psi.clone()));
        cols.push(Column::new(C::COSTS[2].0, psi));
        cols.push(Column::new(C::ITERATIONS, iters));
        cols.push(Column::new(C::FC_STATUS, fc_s));
        cols.push(Column::new(C::COSTS[0].1, f_s));
        cols.push(Column::new(C::COSTS[1].1, t_s));
        cols.push(Column::new(C::COSTS[2].1, e_s));
        Table::new(n, cols)
    }

    #[test]
    fn the_digest_read_in_batches_is_the_whole_tables_direct_count() {
        let dir = tempfile::tempdir().unwrap();
        let n = 3 * crate::report::BATCH_ROWS / 2 + 11;
        let mut out = Output::table(dir.path().join("subsets.parquet"), table(n));
        let tmp = write_temp(&mut out).unwrap();
        commit(&[(tmp, out.path.clone())]).unwrap();
        let d = read_subset_digest(&out.path).unwrap();
        // the same, straight from the whole table
        let t = read_parquet(&out.path).unwrap();
        let s = |c: &str| t.column(c).unwrap().str().unwrap();
        let stat = [s(C::FC_STATUS), s(C::COSTS[0].1), s(C::COSTS[1].1), s(C::COSTS[2].1)];
        let mut by_status: BTreeMap<String, usize> = BTreeMap::new();
        let (mut failed_rows, mut failed) = (0, Vec::new());
        for i in 0..n {
            let mut any = false;
            for (k, st) in stat.iter().enumerate() {
                if let Some(x) = st.get(i).filter(|&x| x != "not-computed") {
                    *by_status.entry(x.to_string()).or_default() += 1;
                }
                if !["optimal", "infeasible", "not-computed"].contains(&&st[i]) {
                    any = true;
                    failed.push((i, k));
                }
            }
            failed_rows += usize::from(any);
        }
        assert!(stat.iter().all(|st| st.iter().any(|x| x.is_none())), "the table has null statuses");
        assert_eq!(d.total, n);
        assert_eq!(d.by_status, by_status);
        assert_eq!(d.failed_rows, failed_rows);
        let names = ["force closure", "Ψ_f", "Ψ_τ", "Ψ_η"];
        let want: Vec<(String, &str, String)> = failed.iter().take(FAILED_LISTED).map(|&(i, k)| (s(C::SYNERGIES)[i].to_string(), names[k], stat[k][i].to_string())).collect();
        let got: Vec<(String, &str, String)> = d.failed.iter().map(|(r, w, st)| (r.name.clone(), *w, st.clone())).collect();
        assert_eq!(got, want);
        let iters = t.column(C::ITERATIONS).unwrap().u32().unwrap();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(iters.get(i).unwrap()));
        let got: Vec<usize> = d.slowest.iter().map(|x| x.1).collect();
        assert_eq!(got, order[..SLOWEST_LISTED].to_vec());
        assert_eq!(d.points, vec![(100.0, 1.0), (10.0, 1.0)]);
        let fwd = t.column(C::NESTED_FORWARD).unwrap().bool().unwrap();
        let single = t.column(C::SINGLE).unwrap().bool().unwrap();
        let drawn: Vec<usize> = (0..n).filter(|&i| fwd.get(i).unwrap() || single.get(i).unwrap()).collect();
        assert_eq!(d.drawn.obj.len(), drawn.len());
        let psi = t.column(C::COSTS[0].0).unwrap().f64().unwrap();
        assert!(drawn.iter().enumerate().all(|(k, &i)| d.drawn.psi_f[k] == psi.get(i) && d.drawn.name[k] == s(C::SYNERGIES)[i]));
        assert_eq!(d.rows_by_object.values().map(Vec::len).sum::<usize>(), drawn.len());
    }
}
