//! The powers of an evaluation summed exactly ([`crate::exact`]) and rounded once: the totals
//! are the same bits whatever the thread count, the order of the particles or their split
//! between the ranks of a domain decomposition.

use crate::exact::ExactSum;
use crate::ledger::Budget;
use crate::scheme::Powers;

/// The summed fields of [`Powers`]: the ledger's terms, then P_gravity, dE_K/dt, dE_I/dt, the
/// walls' force (x, z) and moment.
const SUMS: usize = Budget::TERMS.len() + 6;

/// [`Powers`] being summed: exact sums, maxima and the pair count.
#[derive(Debug, Clone, PartialEq)]
pub struct PowersSum {
    sums: Vec<ExactSum>,
    /// max |u|², max |a|², max v_n/d.
    max: [f64; 3],
    pairs: u64,
}

impl Default for PowersSum {
    fn default() -> Self {
        Self {
            sums: vec![ExactSum::default(); SUMS],
            max: [0.0; 3],
            pairs: 0,
        }
    }
}

impl PowersSum {
    /// Add one particle's terms (its speed and acceleration squared, as the pass forms them).
    #[inline]
    pub fn push(&mut self, p: &Powers) {
        let n = Budget::TERMS.len();
        for (s, v) in self.sums.iter_mut().zip(p.budget.values()) {
            s.push(v);
        }
        let rest = [
            p.p_gravity,
            p.dek_dt,
            p.dei_dt,
            p.wall_force[0],
            p.wall_force[1],
            p.wall_moment,
        ];
        for (s, v) in self.sums[n..].iter_mut().zip(rest) {
            s.push(v);
        }
        self.max[0] = self.max[0].max(p.max_speed);
        self.max[1] = self.max[1].max(p.max_acc);
        self.max[2] = self.max[2].max(p.max_approach);
        self.pairs += p.pairs;
    }

    /// Add the sums of `o`.
    pub fn merge(&mut self, o: &PowersSum) {
        for (s, t) in self.sums.iter_mut().zip(&o.sums) {
            s.merge(t);
        }
        for k in 0..3 {
            self.max[k] = self.max[k].max(o.max[k]);
        }
        self.pairs += o.pairs;
    }

    /// The totals, each sum rounded once (the maxima still squared where pushed so).
    pub fn value(&self) -> Powers {
        let n = Budget::TERMS.len();
        let v: Vec<f64> = self.sums.iter().map(ExactSum::value).collect();
        Powers {
            budget: Budget::from_values(std::array::from_fn(|k| v[k])),
            p_gravity: v[n],
            dek_dt: v[n + 1],
            dei_dt: v[n + 2],
            wall_force: [v[n + 3], v[n + 4]],
            wall_moment: v[n + 5],
            max_speed: self.max[0],
            max_acc: self.max[1],
            max_approach: self.max[2],
            pairs: self.pairs,
        }
    }

    /// The sums as words, for moving them between processes.
    pub fn to_words(&self) -> Vec<i64> {
        let mut w = Vec::with_capacity(SUMS * ExactSum::WORDS + 4);
        for s in &self.sums {
            w.extend(s.to_words());
        }
        w.extend(self.max.map(|m| m.to_bits() as i64));
        w.push(self.pairs as i64);
        w
    }

    /// The sums of [`PowersSum::to_words`]; `None` for words of another layout.
    pub fn from_words(w: &[i64]) -> Option<PowersSum> {
        let k = ExactSum::WORDS;
        if w.len() != SUMS * k + 4 {
            return None;
        }
        let sums = (0..SUMS)
            .map(|s| ExactSum::from_words(&w[s * k..(s + 1) * k]))
            .collect::<Option<Vec<_>>>()?;
        let m = &w[SUMS * k..];
        Some(PowersSum {
            sums,
            max: std::array::from_fn(|a| f64::from_bits(m[a] as u64)),
            pairs: m[3] as u64,
        })
    }
}
