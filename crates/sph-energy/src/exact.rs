//! Exact sums of `f64` values, rounded once to the nearest: the result is the correctly rounded
//! value of the true sum, so it is the same bits in any order, on any number of threads and over
//! any split of the values between processes (docs/architecture.md, "the decomposition").
//!
//! The accumulator is a fixed-point number over the whole range of `f64` (every finite `f64` is
//! an integer multiple of 2⁻¹⁰⁷⁴), held in signed 64-bit limbs of 32-bit digits whose carries are
//! propagated only now and then: Neal's "small superaccumulator" (R. M. Neal, *Fast exact
//! summation using small and large superaccumulators*, arXiv:1505.05571, 2015, §2). Written here
//! because the crates that sum exactly neither merge two accumulators nor move one between
//! processes, which the distributed reduction needs.

/// Bits per digit of a limb.
const DIGIT: u32 = 32;
/// Limbs: bit positions 0 … 2045 (+ 85 bits of one placed mantissa) and a carry limb above.
const LIMBS: usize = 67;
/// Adds between two carry propagations (each add puts less than 2³² into a limb; i64 holds 2⁶³).
const ADDS_PER_NORMALISE: u32 = 1 << 30;

/// The exact sum of the values pushed into it (and of the sums merged into it).
#[derive(Clone, PartialEq, Eq)]
pub struct ExactSum {
    limbs: [i64; LIMBS],
    adds: u32,
    /// The plain sum of the non-finite values pushed (0 while there is none): an infinity or a
    /// NaN, which the result is then.
    special: u64,
}

impl std::fmt::Debug for ExactSum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ExactSum({:e})", self.value())
    }
}

impl Default for ExactSum {
    fn default() -> Self {
        Self {
            limbs: [0; LIMBS],
            adds: 0,
            special: 0f64.to_bits(),
        }
    }
}

impl ExactSum {
    /// Add `x` exactly.
    #[inline]
    pub fn push(&mut self, x: f64) {
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as u32;
        if exp == 0x7ff {
            self.special = (f64::from_bits(self.special) + x).to_bits();
            return;
        }
        let frac = bits & ((1u64 << 52) - 1);
        // x = m 2^(p − 1074): subnormals (exp 0) at p = 0, normals with the hidden bit
        let (m, p) = if exp == 0 {
            (frac, 0)
        } else {
            (frac | (1u64 << 52), exp - 1)
        };
        if m == 0 {
            return;
        }
        let (k, s) = ((p / DIGIT) as usize, p % DIGIT);
        let v = (m as u128) << s;
        let mask = (1u128 << DIGIT) - 1;
        let d = [
            (v & mask) as i64,
            ((v >> DIGIT) & mask) as i64,
            (v >> (2 * DIGIT)) as i64,
        ];
        if bits >> 63 == 0 {
            self.limbs[k] += d[0];
            self.limbs[k + 1] += d[1];
            self.limbs[k + 2] += d[2];
        } else {
            self.limbs[k] -= d[0];
            self.limbs[k + 1] -= d[1];
            self.limbs[k + 2] -= d[2];
        }
        self.adds += 1;
        if self.adds >= ADDS_PER_NORMALISE {
            self.normalise();
        }
    }

    /// Add the sum `o` exactly.
    pub fn merge(&mut self, o: &ExactSum) {
        self.normalise();
        let mut o = o.clone();
        o.normalise();
        for (a, b) in self.limbs.iter_mut().zip(&o.limbs) {
            *a += b;
        }
        if o.special != 0f64.to_bits() {
            self.special = (f64::from_bits(self.special) + f64::from_bits(o.special)).to_bits();
        }
        self.adds = 1;
        self.normalise();
    }

    /// Propagate the carries: every limb but the top one in [0, 2³²).
    fn normalise(&mut self) {
        for k in 0..LIMBS - 1 {
            let c = self.limbs[k] >> DIGIT;
            self.limbs[k] -= c << DIGIT;
            self.limbs[k + 1] += c;
        }
        self.adds = 0;
    }

    /// The limbs as words (with the non-finite part last), for moving the sum between processes.
    pub fn to_words(&self) -> Vec<i64> {
        let mut s = self.clone();
        s.normalise();
        let mut w = s.limbs.to_vec();
        w.push(s.special as i64);
        w
    }

    /// The sum of [`ExactSum::to_words`]; `None` for words of the wrong length.
    pub fn from_words(w: &[i64]) -> Option<ExactSum> {
        if w.len() != LIMBS + 1 {
            return None;
        }
        let mut s = ExactSum::default();
        s.limbs.copy_from_slice(&w[..LIMBS]);
        s.special = w[LIMBS] as u64;
        Some(s)
    }

    /// The words of one sum.
    pub const WORDS: usize = LIMBS + 1;

    /// The exact sum rounded to the nearest `f64` (ties to even); ±∞ beyond the range, the
    /// non-finite values' sum where there were any, +0 for an exact zero.
    pub fn value(&self) -> f64 {
        if self.special != 0f64.to_bits() {
            return f64::from_bits(self.special);
        }
        let mut s = self.clone();
        s.normalise();
        let negative = s.limbs[LIMBS - 1] < 0;
        if negative {
            for l in s.limbs.iter_mut() {
                *l = -*l;
            }
            s.normalise();
        }
        let mag = magnitude(&s.limbs);
        if negative { -mag } else { mag }
    }
}

/// The nonnegative fixed-point number of normalised `limbs` (digits below the top one in
/// [0, 2³²)), rounded to the nearest `f64`.
fn magnitude(limbs: &[i64; LIMBS]) -> f64 {
    let Some(h) = (0..LIMBS).rev().find(|&k| limbs[k] != 0) else {
        return 0.0;
    };
    if h == LIMBS - 1 {
        // the carry limb (bit 2144 on): beyond 2^1024
        return f64::INFINITY;
    }
    // the top three digits as one integer, its bit 0 at position `base`; below them, the sticky
    // bit of every digit left out
    let (acc, base, sticky) = if h < 2 {
        // the lowest two digits: an integer number of 2^-1074, exact below 2^53
        let low = (limbs[0] as u128) | ((limbs[1] as u128) << DIGIT);
        if low < 1u128 << 53 {
            return (low as f64) * f64::from_bits(1);
        }
        (low, 0i64, false)
    } else {
        let acc = ((limbs[h] as u128) << (2 * DIGIT))
            | ((limbs[h - 1] as u128) << DIGIT)
            | limbs[h - 2] as u128;
        (
            acc,
            32 * (h as i64 - 2),
            limbs[..h - 2].iter().any(|&l| l != 0),
        )
    };
    let bits = 128 - acc.leading_zeros() as i64;
    let shift = (bits - 53) as u32;
    let mut m = (acc >> shift) as u64;
    let rem = acc & ((1u128 << shift) - 1);
    let half = 1u128 << (shift - 1);
    if rem > half || (rem == half && (sticky || m & 1 == 1)) {
        m += 1;
    }
    let mut lsb = base + shift as i64 - 1074; // the exponent of m's last bit
    if m == 1u64 << 53 {
        m >>= 1;
        lsb += 1;
    }
    let biased = lsb + 52 + 1023;
    if biased >= 0x7ff {
        return f64::INFINITY;
    }
    f64::from_bits(((biased as u64) << 52) | (m & ((1u64 << 52) - 1)))
}

/// The exact sum of `xs`, rounded once.
pub fn sum(xs: impl IntoIterator<Item = f64>) -> f64 {
    let mut s = ExactSum::default();
    for x in xs {
        s.push(x);
    }
    s.value()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible stream of f64 spread over many binades, both signs, subnormals included.
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut z = seed;
        (0..n)
            .map(|_| {
                z = z
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let e = ((z >> 33) % 2046) as i32 - 1074;
                let m = 1.0 + ((z >> 11) & 0xfffff) as f64 / 1048576.0;
                let s = if z & 1 == 0 { 1.0 } else { -1.0 };
                s * m * 2f64.powi(e.clamp(-1022, 1000)) * if e < -1022 { 1e-10 } else { 1.0 }
            })
            .collect()
    }

    #[test]
    fn two_values_round_as_ieee_addition() {
        // IEEE addition is the correctly rounded sum: the exact sum of two values must equal it
        let v = values(4000, 7);
        for w in v.chunks(2) {
            let (a, b) = (w[0], w[1]);
            let want = a + b;
            if want.is_finite() {
                assert_eq!(sum([a, b]).to_bits(), want.to_bits(), "{a:e} + {b:e}");
            }
        }
        // the same binade, ties and near-ties
        let one_ulp = f64::EPSILON;
        for (a, b) in [
            (1.0, one_ulp / 2.0),
            (1.0, one_ulp / 2.0 * 1.0000001),
            (1.0 + one_ulp, one_ulp / 2.0),
            (3.0, -one_ulp),
            (f64::MAX, f64::MAX * one_ulp / 4.0),
            (f64::MIN_POSITIVE, -f64::from_bits(1)),
            (1e-310, 2e-310),
        ] {
            assert_eq!(sum([a, b]).to_bits(), (a + b).to_bits(), "{a:e} + {b:e}");
        }
    }

    #[test]
    fn cancellation_is_exact() {
        assert_eq!(sum([1e16, 1.0, -1e16]), 1.0);
        assert_eq!(sum([1e308, 1e308, -1e308]), 1e308);
        // ten times f64(0.1) is 1 + 5.55e-17, nearer 1 than the next f64 (a plain sum gives 0.99…9)
        assert_eq!(sum([0.1; 10]), 1.0);
        assert_eq!(sum([1.0, 1e100, 1.0, -1e100]), 2.0);
        assert_eq!(sum([f64::MAX, f64::MAX]), f64::INFINITY);
        assert!(sum([1.0, f64::NAN]).is_nan());
        assert_eq!(sum([1.0, f64::NEG_INFINITY]), f64::NEG_INFINITY);
        assert_eq!(sum([]), 0.0);
    }

    #[test]
    fn order_and_split_do_not_change_the_bits() {
        let v = values(20_000, 11);
        let whole = sum(v.iter().copied());
        let mut rev = v.clone();
        rev.reverse();
        assert_eq!(sum(rev).to_bits(), whole.to_bits());
        // split in three parts, merged in another order, through words
        let (a, rest) = v.split_at(5000);
        let (b, c) = rest.split_at(9001);
        let part = |xs: &[f64]| {
            let mut s = ExactSum::default();
            xs.iter().for_each(|&x| s.push(x));
            ExactSum::from_words(&s.to_words()).unwrap()
        };
        let mut m = part(c);
        m.merge(&part(a));
        m.merge(&part(b));
        assert_eq!(m.value().to_bits(), whole.to_bits());
        // against an independent reference: values that are integers sum exactly in i128
        let ints: Vec<f64> = (0..10_000)
            .map(|i| ((i * 7919) % 20011) as f64 * if i % 3 == 0 { -1.0 } else { 1.0 })
            .collect();
        let exact: i128 = ints.iter().map(|&x| x as i128).sum();
        assert_eq!(sum(ints), exact as f64);
    }
}
