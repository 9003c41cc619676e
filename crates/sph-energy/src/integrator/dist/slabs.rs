//! The slabs of a domain decomposition: layers along one axis (written x here), cut from the
//! particles' histogram.

use super::LAYERS_PER_SUPPORT;
use crate::comm::{Reader, Timed, put_f64s};
use crate::particles::State;
use crate::scheme::nd::SchemeNd;

/// The slabs: layers of width `width` along x from `x0`, rank r owning layers
/// `first[r] .. first[r + 1]` (the first from 0, the last to infinity).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Slabs {
    pub x0: f64,
    pub width: f64,
    pub first: Vec<usize>,
}

impl Slabs {
    /// The layer of x (layer 0 below x0).
    #[inline]
    pub fn layer(&self, x: f64) -> usize {
        let f = (x - self.x0) / self.width;
        if f > 0.0 { f as usize } else { 0 }
    }

    /// The rank owning a particle at x.
    #[inline]
    pub fn owner(&self, x: f64) -> usize {
        let l = self.layer(x);
        self.first.partition_point(|&b| b <= l) - 1
    }

    /// Slabs over `ranks` with the counts per layer `counts` split as evenly as whole layers
    /// allow (rank r starts at the first layer before which r/ranks of the particles lie).
    pub fn balanced(x0: f64, width: f64, counts: &[u64], ranks: usize) -> Slabs {
        let total: u64 = counts.iter().sum();
        let mut first = vec![0usize; ranks + 1];
        let (mut cum, mut l) = (0u64, 0usize);
        for (r, f) in first.iter_mut().enumerate().take(ranks).skip(1) {
            while l < counts.len() && (cum as u128) * (ranks as u128) < (r as u128) * total as u128
            {
                cum += counts[l];
                l += 1;
            }
            *f = l;
        }
        first[ranks] = usize::MAX;
        Slabs { x0, width, first }
    }

    /// The layers' counts of `xs` from `x0` up to the layer of `hi`.
    fn histogram(x0: f64, width: f64, hi: f64, xs: &[f64]) -> Vec<u64> {
        let probe = Slabs {
            x0,
            width,
            first: vec![0, usize::MAX],
        };
        let n = if hi.is_finite() {
            probe.layer(hi) + 1
        } else {
            1
        };
        let mut counts = vec![0u64; n];
        for &x in xs {
            counts[probe.layer(x).min(n - 1)] += 1;
        }
        counts
    }

    /// The slabs for `ranks` ranks of the whole whose x positions are `xs`.
    pub fn of_whole(xs: &[f64], width: f64, ranks: usize) -> Slabs {
        let lo = xs.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        let hi = xs.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        let x0 = if lo.is_finite() { lo } else { 0.0 };
        Slabs::balanced(x0, width, &Slabs::histogram(x0, width, hi, xs), ranks)
    }

    /// [`Slabs::of_whole`] of the ranks' positions together, each rank with its `xs` (the
    /// same slabs, from the histograms' exact sum).
    pub fn cut(comm: &mut Timed, xs: &[f64], width: f64) -> Slabs {
        let lo = min_all(comm, &[xs.iter().fold(f64::INFINITY, |m, &x| m.min(x))])[0];
        let hi = -min_all(
            comm,
            &[-xs.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x))],
        )[0];
        let x0 = if lo.is_finite() { lo } else { 0.0 };
        let counts = Slabs::histogram(x0, width, hi, xs);
        let n = counts.len();
        let mut bytes = Vec::new();
        for c in &counts {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        let mut total = vec![0u64; n];
        for b in comm.all_gather(bytes) {
            let mut r = Reader::new(&b);
            for t in total.iter_mut() {
                *t += r.u64();
            }
        }
        Slabs::balanced(x0, width, &total, comm.comm.size())
    }
}

/// The componentwise minimum over the ranks of `v` (exact).
pub(super) fn min_all(comm: &mut Timed, v: &[f64]) -> Vec<f64> {
    let mut b = Vec::new();
    put_f64s(&mut b, v.iter().copied());
    let mut m = vec![f64::INFINITY; v.len()];
    for g in comm.all_gather(b) {
        let mut r = Reader::new(&g);
        for x in m.iter_mut() {
            let y = r.f64();
            *x = if y < *x { y } else { *x };
        }
    }
    m
}

/// The axis the slabs are cut along: the first that is not periodic (x where it is open or
/// walled), so that each rank's cell rows along the periodic axes are the box's own; `None`
/// where every axis is periodic.
pub fn slab_axis<const D: usize>(domain: &crate::domain::Domain<D>) -> Option<usize> {
    (0..D).find(|&a| !domain.periodic(a))
}

/// The slabs' axis and layer width for `scheme`.
pub(super) fn cut_of<const D: usize>(scheme: &SchemeNd<D>) -> (usize, f64) {
    let axis = slab_axis(&scheme.domain)
        .expect("a box periodic along every axis has no axis to cut (run::ranks refuses it first)");
    (axis, scheme.kernel.support() / LAYERS_PER_SUPPORT as f64)
}

/// The slabs of `whole` over `ranks` and each rank's particles (indices, increasing).
pub(super) fn cut_whole<const D: usize>(
    axis: usize,
    width: f64,
    ranks: usize,
    whole: &State<D>,
) -> (Slabs, Vec<Vec<usize>>) {
    let xs: Vec<f64> = whole.pos.iter().map(|p| p[axis]).collect();
    let slabs = Slabs::of_whole(&xs, width, ranks);
    let mut owned = vec![Vec::new(); ranks];
    for (i, &x) in xs.iter().enumerate() {
        owned[slabs.owner(x)].push(i);
    }
    (slabs, owned)
}
