//! The one lane type of the vectorised passes: four f64 lanes written as plain arrays, so that the
//! compiler chooses the instructions where the code is compiled: two SSE2 registers in the
//! baseline x86-64 build, one AVX register inside a function compiled for AVX2 (a crate such as
//! `wide` fixes its instructions when it is compiled, so its lanes stay SSE2 there). Every
//! operation is lane by lane and IEEE-exact (no fused multiply-add), so both forms give bitwise
//! the same results.

use std::ops::{Add, BitAnd, Div, Mul, Sub, SubAssign};

/// Four f64 lanes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(align(32))]
pub struct F64x4(pub [f64; 4]);

/// A lane mask (the result of a comparison).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct M64x4([u64; 4]);

macro_rules! lanes {
    ($f:expr) => {
        F64x4([$f(0), $f(1), $f(2), $f(3)])
    };
}

impl F64x4 {
    pub const ZERO: F64x4 = F64x4([0.0; 4]);
    pub const ONE: F64x4 = F64x4([1.0; 4]);

    #[inline(always)]
    pub fn new(a: [f64; 4]) -> Self {
        F64x4(a)
    }

    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        F64x4([v; 4])
    }

    #[inline(always)]
    pub fn to_array(self) -> [f64; 4] {
        self.0
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        lanes!(|l: usize| self.0[l].sqrt())
    }

    /// The larger of each pair of lanes, `o` where `self` is not greater (NaN included): the
    /// one-instruction maximum of x86 (`f64::max` adds a NaN fix-up).
    #[inline(always)]
    pub fn max_or(self, o: Self) -> Self {
        lanes!(|l: usize| if self.0[l] > o.0[l] {
            self.0[l]
        } else {
            o.0[l]
        })
    }

    #[inline(always)]
    pub fn simd_lt(self, o: Self) -> M64x4 {
        M64x4(std::array::from_fn(|l| {
            if self.0[l] < o.0[l] { u64::MAX } else { 0 }
        }))
    }

    #[inline(always)]
    pub fn simd_gt(self, o: Self) -> M64x4 {
        M64x4(std::array::from_fn(|l| {
            if self.0[l] > o.0[l] { u64::MAX } else { 0 }
        }))
    }

    #[inline(always)]
    pub fn simd_ge(self, o: Self) -> M64x4 {
        M64x4(std::array::from_fn(|l| {
            if self.0[l] >= o.0[l] { u64::MAX } else { 0 }
        }))
    }
}

impl M64x4 {
    /// `t` in the lanes of the mask, `f` elsewhere.
    #[inline(always)]
    pub fn select(self, t: F64x4, f: F64x4) -> F64x4 {
        lanes!(|l: usize| f64::from_bits(
            (t.0[l].to_bits() & self.0[l]) | (f.0[l].to_bits() & !self.0[l])
        ))
    }

    /// `v` in the lanes of the mask, +0 elsewhere (one AND).
    #[inline(always)]
    pub fn keep(self, v: F64x4) -> F64x4 {
        lanes!(|l: usize| f64::from_bits(v.0[l].to_bits() & self.0[l]))
    }

    /// Number of lanes set.
    #[inline(always)]
    pub fn count(self) -> u32 {
        self.0.iter().map(|&b| (b & 1) as u32).sum()
    }
}

impl BitAnd for M64x4 {
    type Output = M64x4;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M64x4(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                lanes!(|l: usize| self.0[l] $op o.0[l])
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl std::ops::AddAssign for F64x4 {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for F64x4 {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// The constants of a gathered pass (one target against four neighbours a window, a kernel of
/// support s and 1/h): s², the least r² evaluated (1e-12 s²), 1/h, 1/(2h), and the masks of the
/// lanes below each count.
#[derive(Debug, Clone, Copy)]
pub struct GatherConst {
    pub support2: F64x4,
    pub r2_floor: F64x4,
    pub inv_h: F64x4,
    pub half_inv_h: F64x4,
    pub one: F64x4,
    pub two: F64x4,
    pub zero: F64x4,
    /// `below[k]`: the lanes < k
    pub below: [M64x4; 5],
}

impl GatherConst {
    pub fn new(support2: f64, inv_h: f64) -> Self {
        let splat = F64x4::splat;
        let lane = F64x4::new([0.0, 1.0, 2.0, 3.0]);
        GatherConst {
            support2: splat(support2),
            r2_floor: splat(1e-12 * support2),
            inv_h: splat(inv_h),
            half_inv_h: splat(0.5 * inv_h),
            one: F64x4::ONE,
            two: splat(2.0),
            zero: F64x4::ZERO,
            below: std::array::from_fn(|k| lane.simd_lt(splat(k as f64))),
        }
    }
}

/// The four values of `v` from `at`.
#[inline(always)]
pub fn load(v: &[f64], at: usize) -> F64x4 {
    F64x4(v[at..at + 4].try_into().unwrap())
}

/// Sum of the four lanes in a fixed order.
#[inline(always)]
pub fn lane_sum(v: F64x4) -> f64 {
    let a = v.0;
    (a[0] + a[1]) + (a[2] + a[3])
}

/// The instruction-set form of the vectorised passes (the fluid pair pass and the diagnostics'
/// fused pass). Every form gives bitwise the same results: the lanes are IEEE operations in a
/// fixed order and the compiler emits no fused multiply-add on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SimdForm {
    /// The AVX2 form (x86-64-v3: AVX2, FMA, BMI1/2, LZCNT, POPCNT) where the CPU has it, else the
    /// baseline.
    #[default]
    Auto,
    /// The baseline instruction set of the build (SSE2 on x86-64).
    Baseline,
}

impl SimdForm {
    /// Whether this form runs the AVX2 code on this CPU.
    pub fn avx2(self) -> bool {
        self == SimdForm::Auto && avx2_available()
    }

    /// The form that runs: "avx2" or "sse2" (the baseline build).
    pub fn name(self) -> &'static str {
        if self.avx2() { "avx2" } else { "sse2" }
    }
}

/// Whether the CPU has the features of the AVX2 forms (detected once).
pub fn avx2_available() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(detected)
}

#[cfg(target_arch = "x86_64")]
fn detected() -> bool {
    use std::arch::is_x86_feature_detected as has;
    has!("avx2") && has!("fma") && has!("bmi1") && has!("bmi2") && has!("lzcnt") && has!("popcnt")
}

#[cfg(not(target_arch = "x86_64"))]
fn detected() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::lcg;

    #[test]
    fn lanes_are_the_scalar_ieee_operations() {
        let mut s = 7u64;
        let special = [0.0, -0.0, 1e-310, f64::INFINITY, f64::NAN, 1.0];
        for round in 0..200 {
            let mut pick = |l: usize| {
                if round % 10 == 0 {
                    special[(l + round / 10) % special.len()]
                } else {
                    4.0 * lcg(&mut s) - 1.0
                }
            };
            let a = F64x4([pick(0), pick(1), pick(2), pick(3)]);
            let b = F64x4(std::array::from_fn(|_| 4.0 * lcg(&mut s) - 2.0));
            let same = |v: F64x4, f: &dyn Fn(f64, f64) -> f64| {
                for l in 0..4 {
                    let r = f(a.0[l], b.0[l]);
                    assert!(
                        v.0[l].to_bits() == r.to_bits() || (v.0[l].is_nan() && r.is_nan()),
                        "lane {l}: {} against {r}",
                        v.0[l]
                    );
                }
            };
            same(a + b, &|x, y| x + y);
            same(a - b, &|x, y| x - y);
            same(a * b, &|x, y| x * y);
            same(a / b, &|x, y| x / y);
            same(a.sqrt(), &|x, _| x.sqrt());
            same(a.max_or(b), &|x, y| if x > y { x } else { y });
            let lt = a.simd_lt(b);
            let inside = lt & a.simd_gt(F64x4::ZERO) & b.simd_ge(F64x4::splat(-1.0));
            same(inside.select(a, b), &|x, y| {
                if x < y && x > 0.0 && y >= -1.0 { x } else { y }
            });
            same(inside.keep(a), &|x, y| {
                if x < y && x > 0.0 && y >= -1.0 {
                    x
                } else {
                    0.0
                }
            });
            let expect = (0..4)
                .filter(|&l| a.0[l] < b.0[l] && a.0[l] > 0.0 && b.0[l] >= -1.0)
                .count();
            assert_eq!(inside.count() as usize, expect);
        }
    }
}
