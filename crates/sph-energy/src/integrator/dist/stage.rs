//! One stage of RK4 over the ranks: the halo's exchange, and the right-hand side of the own
//! particles with the whole's powers (a moving tank's structure driven by the whole's load).

use super::Dist;
use super::slabs::min_all;
use super::{HALO_LAYERS, Source};
use crate::comm::{Reader, put_f64s};
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::particles::{RigState, Vector};
use crate::scheme::Powers;
use crate::scheme::nd::{Part, PowersSum, lower_corner};

/// A rank's [`PowersSum`] from its words' little-endian bytes.
fn sum_of_bytes(b: &[u8]) -> PowersSum {
    let mut r = Reader::new(b);
    let mut w = Vec::new();
    while !r.is_empty() {
        w.push(r.u64() as i64);
    }
    PowersSum::from_words(&w).expect("every rank sums the same layout")
}

/// The first point that is not finite among the own `pos`, by index in the whole.
fn first_bad<const D: usize>(pos: &[Vector<D>], index: &[usize]) -> Option<(usize, Vector<D>)> {
    (0..pos.len())
        .find(|&i| !pos[i].iter().all(|x| x.is_finite()))
        .map(|i| (index[i], pos[i]))
}

impl<const D: usize> Dist<'_, D> {
    /// Send this stage's own values to the ranks whose halo they are, receive this rank's
    /// halo, and lay out the local particles (the halo chosen at the step's first stage).
    pub(super) fn exchange(
        &mut self,
        index: &[usize],
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        rho: &[f64],
        mass: &[f64],
        first: bool,
    ) {
        let (me, size) = (self.comm.comm.rank(), self.comm.comm.size());
        if first {
            self.send = vec![Vec::new(); size];
            let w = HALO_LAYERS;
            for (i, p) in pos.iter().enumerate() {
                let l = self.slabs.layer(p[self.axis]);
                for q in (0..size).filter(|&q| q != me) {
                    let (a, b) = (self.slabs.first[q], self.slabs.first[q + 1]);
                    if l + w >= a && l < b.saturating_add(w) {
                        self.send[q].push(i);
                    }
                }
            }
        }
        let msgs: Vec<Vec<u8>> = self
            .send
            .iter()
            .map(|list| {
                let mut b = Vec::with_capacity(list.len() * (3 + 2 * D) * 8);
                for &i in list {
                    b.extend_from_slice(&(index[i] as u64).to_le_bytes());
                    put_f64s(&mut b, pos[i].iter().chain(&vel[i]).copied());
                    put_f64s(&mut b, [rho[i], mass[i]]);
                }
                b
            })
            .collect();
        let got = if size > 1 {
            self.comm.all_to_all(msgs)
        } else {
            vec![Vec::new()]
        };
        self.halo = got
            .iter()
            .map(|g| {
                let mut r = Reader::new(g);
                let mut v = Vec::new();
                while !r.is_empty() {
                    let gi = r.u64() as usize;
                    let p = std::array::from_fn(|_| r.f64());
                    let u = std::array::from_fn(|_| r.f64());
                    v.push((gi, p, u, r.f64(), r.f64()));
                }
                v
            })
            .collect();
        if first {
            let mut all: Vec<(usize, Source)> =
                (0..pos.len()).map(|i| (index[i], Source::Own(i))).collect();
            for (q, h) in self.halo.iter().enumerate() {
                all.extend(h.iter().enumerate().map(|(k, x)| (x.0, Source::Halo(q, k))));
            }
            all.sort_unstable_by_key(|x| x.0);
            self.merged = all.into_iter().map(|x| x.1).collect();
            self.own_slot = vec![0; pos.len()];
            self.mask = vec![false; self.merged.len()];
            for (k, s) in self.merged.iter().enumerate() {
                if let Source::Own(i) = *s {
                    self.own_slot[i] = k;
                    self.mask[k] = true;
                }
            }
        }
        let n = self.merged.len();
        self.lpos.clear();
        self.lvel.clear();
        self.lrho.clear();
        self.lmass.clear();
        for k in 0..n {
            let (p, u, r, m) = match self.merged[k] {
                Source::Own(i) => (pos[i], vel[i], rho[i], mass[i]),
                Source::Halo(q, j) => {
                    let h = &self.halo[q][j];
                    (h.1, h.2, h.3, h.4)
                }
            };
            self.lpos.push(p);
            self.lvel.push(u);
            self.lrho.push(r);
            self.lmass.push(m);
        }
    }

    /// The rates of the own particles at the local layout, and the whole's powers.
    pub(super) fn evaluate(
        &mut self,
        index: &[usize],
        t: f64,
        rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        // a position that is not finite, on any rank, stops every rank with the same error
        let own: Vec<Vector<D>> = self.own_slot.iter().map(|&k| self.lpos[k]).collect();
        let bad = first_bad(&own, index).map_or([f64::INFINITY; 1], |b| [b.0 as f64]);
        let mut v = bad.to_vec();
        v.extend(lower_corner(&self.lpos));
        let m = min_all(&mut self.comm, &v);
        if m[0].is_finite() {
            let i = m[0] as usize;
            let position = index
                .iter()
                .position(|&g| g == i)
                .map_or_else(Vec::new, |k| own[k].to_vec());
            return Err(NeighbourError::NonFinite { index: i, position });
        }
        let fluid_lo: Vector<D> = std::array::from_fn(|a| m[1 + a]);
        let comm = &mut self.comm;
        let mut ghost_lo = |lo: Vector<D>| -> Vector<D> {
            let m = min_all(comm, &lo);
            std::array::from_fn(|a| m[a])
        };
        let part = Part {
            owned: &self.mask,
            fluid_lo,
            ghost_lo: &mut ghost_lo,
        };
        let sum = self.scheme.rhs_part(
            &mut self.ws,
            t,
            rig,
            &self.lpos,
            &self.lvel,
            &self.lrho,
            &self.lmass,
            Some(part),
        );
        // every rank's sums, or its error (a 0 word, then its text): all stop alike
        let mut b = Vec::new();
        match &sum {
            Ok(sum) => {
                b.extend_from_slice(&1u64.to_le_bytes());
                for w in sum.to_words() {
                    b.extend_from_slice(&w.to_le_bytes());
                }
            }
            Err(e) => {
                b.extend_from_slice(&0u64.to_le_bytes());
                b.extend_from_slice(e.to_string().as_bytes());
            }
        }
        let said = self.comm.all_gather(b);
        if let Some((rank, g)) = said
            .iter()
            .enumerate()
            .find(|(_, g)| Reader::new(g).u64() == 0)
        {
            return Err(sum.err().unwrap_or_else(|| NeighbourError::OnRank {
                rank,
                message: String::from_utf8_lossy(&g[8..]).into_owned(),
            }));
        }
        let mut total = PowersSum::default();
        for g in said {
            total.merge(&sum_of_bytes(&g[8..]));
        }
        let mut pw = total.value();
        // a moving tank: its structure driven by the whole's load, then the frame's body force
        // on the own particles, its power summed over the ranks in rank order as above
        let sample = match self.scheme.planar.clone() {
            Some(tank) => {
                let kin = self.scheme.planar_kinematics(&tank, t, rig, &pw);
                let body = self.scheme.add_planar_body(
                    &tank,
                    &kin,
                    &mut self.ws,
                    &self.lpos,
                    &self.lvel,
                    &self.lmass,
                    Some(&self.mask),
                );
                let b: Vec<u8> = body
                    .to_words()
                    .iter()
                    .flat_map(|w| w.to_le_bytes())
                    .collect();
                let mut whole = PowersSum::default();
                for g in self.comm.all_gather(b) {
                    whole.merge(&sum_of_bytes(&g));
                }
                Some(
                    self.scheme
                        .planar_sample(&tank, kin, t, rig, &whole, &mut pw),
                )
            }
            None => None,
        };
        pw.max_speed = pw.max_speed.sqrt();
        pw.max_acc = pw.max_acc.sqrt();
        Ok((pw, sample))
    }
}
