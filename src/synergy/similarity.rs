//! Are two sets of synergies the same? Each synergy of one set matched to one of the other
//! (the pairing that maximises the sum of |cosines|), and the principal angles between the
//! subspaces their first k synergies span. Synergies are unit vectors in joint space; angles in
//! rad. No I/O.

use nalgebra::DMatrix as Mat;

use crate::linalg::singular_values;

/// The pairing of rows to columns that maximises the sum of `weight[i][j]` over the pairs
/// (rows ≤ columns; every row gets a distinct column): the Hungarian method with potentials,
/// O(rows² · columns). Ties go to the lower column index, so the answer is deterministic.
pub fn best_assignment(weight: &[Vec<f64>]) -> Vec<usize> {
    let rows = weight.len();
    if rows == 0 {
        return Vec::new();
    }
    let cols = weight[0].len();
    assert!(rows <= cols, "best_assignment needs rows ≤ columns");
    // minimise −weight; index 0 is the method's virtual row and column
    let cost = |i: usize, j: usize| -weight[i - 1][j - 1];
    let mut u = vec![0.0; rows + 1];
    let mut v = vec![0.0; cols + 1];
    let mut owner = vec![0usize; cols + 1];
    let mut way = vec![0usize; cols + 1];
    for i in 1..=rows {
        owner[0] = i;
        let mut j0 = 0;
        let mut min_to = vec![f64::INFINITY; cols + 1];
        let mut used = vec![false; cols + 1];
        loop {
            used[j0] = true;
            let i0 = owner[j0];
            let (mut delta, mut j1) = (f64::INFINITY, 0);
            for j in 1..=cols {
                if !used[j] {
                    let reduced = cost(i0, j) - u[i0] - v[j];
                    if reduced < min_to[j] {
                        min_to[j] = reduced;
                        way[j] = j0;
                    }
                    if min_to[j] < delta {
                        delta = min_to[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=cols {
                if used[j] {
                    u[owner[j]] += delta;
                    v[j] -= delta;
                } else {
                    min_to[j] -= delta;
                }
            }
            j0 = j1;
            if owner[j0] == 0 {
                break;
            }
        }
        while j0 != 0 {
            let j1 = way[j0];
            owner[j0] = owner[j1];
            j0 = j1;
        }
    }
    let mut of_row = vec![0usize; rows];
    for j in 1..=cols {
        if owner[j] != 0 {
            of_row[owner[j] - 1] = j - 1;
        }
    }
    of_row
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Each synergy of `a` with its match in `b` (an index into `b`) and the |cosine| between
/// them, under the pairing that maximises the sum of |cosines| ([`best_assignment`]). `a` may
/// hold more synergies than `b`: then the pairing is made from `b`'s side and the synergies of
/// `a` left over get `None`.
pub fn matched_cosines(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Option<(usize, f64)>> {
    let w: Vec<Vec<f64>> = a.iter().map(|x| b.iter().map(|y| dot(x, y).abs()).collect()).collect();
    if a.len() <= b.len() {
        best_assignment(&w).into_iter().enumerate().map(|(i, j)| Some((j, w[i][j]))).collect()
    } else {
        let wt: Vec<Vec<f64>> = (0..b.len()).map(|j| w.iter().map(|row| row[j]).collect()).collect();
        let mut out = vec![None; a.len()];
        for (j, i) in best_assignment(&wt).into_iter().enumerate() {
            out[i] = Some((j, w[i][j]));
        }
        out
    }
}

/// The principal angles between the subspaces spanned by `a[..k]` and `b[..k]` (orthonormal
/// synergies), smallest first. Their cosines are the singular values of AₖᵀBₖ and their sines
/// those of Bₖ − Aₖ(AₖᵀBₖ), the part of Bₖ outside span Aₖ; each angle comes from the better
/// conditioned of the two (the sine below 45°, the cosine above), so that small angles keep
/// their digits (Knyazev & Argentati, SIAM J. Sci. Comput. 23 (2002) 2008–2040).
pub fn principal_angles(a: &[Vec<f64>], b: &[Vec<f64>], k: usize) -> Vec<f64> {
    let n = a.first().map_or(0, Vec::len);
    let m = Mat::<f64>::from_fn(k, k, |i, j| dot(&a[i], &b[j]));
    let r = Mat::<f64>::from_fn(n, k, |row, j| b[j][row] - (0..k).map(|i| a[i][row] * m[(i, j)]).sum::<f64>());
    let (mut cos, mut sin) = (singular_values(&m), singular_values(&r));
    cos.sort_by(|x, y| y.total_cmp(x));
    sin.sort_by(f64::total_cmp);
    cos.iter()
        .zip(sin.iter().chain(std::iter::repeat(&0.0)))
        .map(|(&c, &s)| if c * c < 0.5 { c.clamp(0.0, 1.0).acos() } else { s.clamp(0.0, 1.0).asin() })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for p in permutations(n - 1) {
            for at in 0..=p.len() {
                let mut q = p.clone();
                q.insert(at, n - 1);
                out.push(q);
            }
        }
        out
    }

    #[test]
    fn the_assignment_is_the_best_of_every_permutation() {
        let mut x = 0.37_f64;
        for _ in 0..20 {
            let w: Vec<Vec<f64>> = (0..5)
                .map(|_| (0..5).map(|_| { x = (x * 7.3 + 0.11).fract(); x }).collect())
                .collect();
            let got = best_assignment(&w);
            let sum = |p: &[usize]| p.iter().enumerate().map(|(i, &j)| w[i][j]).sum::<f64>();
            let best = permutations(5).iter().map(|p| sum(p)).fold(f64::NEG_INFINITY, f64::max);
            assert!((sum(&got) - best).abs() < 1e-12, "{} vs {best}", sum(&got));
            let mut cols = got.clone();
            cols.sort();
            assert_eq!(cols, vec![0, 1, 2, 3, 4]);
        }
    }

    #[test]
    fn permuted_and_flipped_synergies_match_exactly_and_rotated_ones_by_their_angle() {
        let e = |i: usize| (0..4).map(|j| f64::from(u8::from(i == j))).collect::<Vec<f64>>();
        let a = vec![e(0), e(1), e(2), e(3)];
        let b = vec![e(2).iter().map(|v| -v).collect(), e(0), e(3), e(1)];
        let m = matched_cosines(&a, &b);
        assert_eq!(m, vec![Some((1, 1.0)), Some((3, 1.0)), Some((0, 1.0)), Some((2, 1.0))]);
        // b's first two span a's first and third: one angle 0, one a right angle
        let th = principal_angles(&a, &b, 2);
        assert!(th[0].abs() < 1e-12 && (th[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{th:?}");
        // a plane rotated by 0.3 rad about a line in it: angles 0 and 0.3
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let r = vec![e(0), vec![0.0, c, s, 0.0]];
        let th = principal_angles(&a, &r, 2);
        assert!(th[0].abs() < 1e-15 && (th[1] - 0.3).abs() < 1e-15, "{th:?}");
        // more synergies on a's side than b's: the extra one is unmatched
        let m = matched_cosines(&a, &b[..2]);
        assert_eq!(m.iter().filter(|x| x.is_none()).count(), 2);
        assert_eq!(m[2], Some((0, 1.0)));
    }
}
