//! f64 lanes: one value per program solved in lockstep, arithmetic lane by lane (the same
//! IEEE operations as on one f64, so each lane's bits are those of a solve alone), and the
//! short vector kernels (dot, axpy, norm) over them.

// index loops are deliberate here: they vectorise where iterator adaptors were not inlined
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// One f64 per lane; arithmetic lane by lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lanes<const L: usize>(pub(super) [f64; L]);

impl<const L: usize> Default for Lanes<L> {
    fn default() -> Self {
        Lanes([0.0; L])
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = self.0;
                for l in 0..L {
                    r[l] = self.0[l] $op o.0[l];
                }
                Lanes(r)
            }
        }
        impl<const L: usize> $tr<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                let mut r = self.0;
                for l in 0..L {
                    r[l] = self.0[l] $op o;
                }
                Lanes(r)
            }
        }
    };
}
macro_rules! lane_assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            #[inline(always)]
            fn $f(&mut self, o: Self) {
                for l in 0..L {
                    self.0[l] = self.0[l] $op o.0[l];
                }
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);
lane_assign!(AddAssign, add_assign, +);
lane_assign!(SubAssign, sub_assign, -);
lane_assign!(MulAssign, mul_assign, *);

impl<const L: usize> Sub<Lanes<L>> for f64 {
    type Output = Lanes<L>;
    #[inline(always)]
    fn sub(self, o: Lanes<L>) -> Lanes<L> {
        o.map(|v| self - v)
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
}

/// One flag per lane.
pub(super) type Mask<const L: usize> = [bool; L];

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    pub(super) fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
    #[inline(always)]
    pub(super) fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = f(*v);
        }
        Lanes(r)
    }
    #[inline(always)]
    pub(super) fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for l in 0..L {
            r[l] = f(self.0[l], o.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    pub(super) fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> Mask<L> {
        let mut r = [false; L];
        for l in 0..L {
            r[l] = f(self.0[l], o.0[l]);
        }
        r
    }
    #[inline(always)]
    pub(super) fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    pub(super) fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    /// Lane by lane: `if mask { self } else { other }`.
    #[inline(always)]
    pub(super) fn select(mask: Mask<L>, a: Self, b: Self) -> Self {
        let mut r = b.0;
        for l in 0..L {
            if mask[l] {
                r[l] = a.0[l];
            }
        }
        Lanes(r)
    }
}

/// aᵀb with four independent partial sums (a fixed order, so results do not depend on
/// threads, and one the compiler can vectorise).
#[inline(always)]
pub(super) fn dot<const L: usize>(a: &[Lanes<L>], b: &[Lanes<L>]) -> Lanes<L> {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    if n < 4 {
        // the second-order cones of contacts have 2 or 3 tangential rows: the same sum as
        // below (all of it in the tail), without the chunking
        let mut tail = Lanes::default();
        for i in 0..n {
            tail += a[i] * b[i];
        }
        return tail;
    }
    let mut acc = [Lanes::default(); 4];
    let whole = n - n % 4;
    // index loops, not chunk iterators: the iterator adaptors are not always inlined
    let mut i = 0;
    while i < whole {
        for k in 0..4 {
            acc[k] += a[i + k] * b[i + k];
        }
        i += 4;
    }
    let mut tail = Lanes::default();
    for i in whole..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// y += α x.
#[inline(always)]
pub(super) fn axpy<const L: usize>(alpha: Lanes<L>, x: &[Lanes<L>], y: &mut [Lanes<L>]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * *xi;
    }
}

/// y_j += Σ_i coef(i) g_ij, i = 0..m in order, g_ij = `g[i * stride + j]`: each y_j the same
/// sum, bit for bit, as m calls of [`axpy`], with y held in registers four at a time.
#[inline(always)]
pub(super) fn add_weighted_rows<const L: usize>(
    coef: impl Fn(usize) -> Lanes<L>,
    m: usize,
    g: &[Lanes<L>],
    stride: usize,
    y: &mut [Lanes<L>],
) {
    let n = y.len();
    if m == 0 {
        return;
    }
    let g = &g[..(m - 1) * stride + n];
    let mut j = 0;
    while j + 4 <= n {
        columns::<L, 4>(&coef, m, g, stride, j, y);
        j += 4;
    }
    // the last one to three columns in one pass too: each sum is a chain of dependent
    // additions, which a pass per column would wait on
    match n - j {
        3 => columns::<L, 3>(&coef, m, g, stride, j, y),
        2 => columns::<L, 2>(&coef, m, g, stride, j, y),
        1 => columns::<L, 1>(&coef, m, g, stride, j, y),
        _ => {}
    }
}

/// y_j, …, y_{j+W−1} of [`add_weighted_rows`], held in registers through one pass over i.
#[inline(always)]
fn columns<const L: usize, const W: usize>(
    coef: &impl Fn(usize) -> Lanes<L>,
    m: usize,
    g: &[Lanes<L>],
    stride: usize,
    j: usize,
    y: &mut [Lanes<L>],
) {
    let mut acc: [Lanes<L>; W] = std::array::from_fn(|q| y[j + q]);
    for i in 0..m {
        let a = coef(i);
        let row = &g[i * stride + j..i * stride + j + W];
        for q in 0..W {
            acc[q] += a * row[q];
        }
    }
    y[j..j + W].copy_from_slice(&acc);
}

#[inline(always)]
pub(super) fn norm<const L: usize>(a: &[Lanes<L>]) -> Lanes<L> {
    dot(a, a).sqrt()
}

/// Lane l of each element of `v`, appended to `out`.
pub(super) fn lane_of<const L: usize>(v: &[Lanes<L>], l: usize, out: &mut Vec<f64>) {
    out.extend(v.iter().map(|x| x.0[l]));
}
