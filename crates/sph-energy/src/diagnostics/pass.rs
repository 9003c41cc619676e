//! The diagnostics pass over a state ([`Diagnostics::evaluate`]): the cloud of fluid particles
//! and wall ghosts, its MLS gradients and free-surface detection in one vectorised pass
//! (`mls_sums`), the second-order forms where the support is cut (`mls_quadratic`), and the
//! dissipation powers of [`super::dissipation`]. It reads the state and never changes it.

use super::dissipation::{
    BULK_COEFFICIENT, Convention, DissipationPowers, LAMBDA_OVER_MU, LAMBDA_QUADRATIC,
    ParticleFields, fs_integrand, strain_rate_squared,
};
use super::free_surface::{Class, SurfaceInfo, classify};
use super::mls::Gradient;
use super::mls_quadratic::quadratic_at;
use super::mls_sums::{CloudSorted, FusedConst, point_sums};
use crate::boundary::Ghosts;
use crate::kernel::WendlandC2;
use crate::neighbours::{CellList, NeighbourError};
use crate::particles::{State, Vec2};
use crate::scheme::Scheme;
use rayon::prelude::*;

impl Diagnostics {
    /// The integrand of eq. (IV.36) times the line element, for surface particle `i`, evaluated
    /// on the surface (docs/theory.md §7.3). The line element at the particles ΔS_i (half the
    /// chords to the neighbouring surface particles; V_i^{1/2} where a side has none) gives the
    /// thickness V_i/ΔS_i of the particle's layer; the surface lies half of it outside,
    /// c = r_i + δ n_i, δ = ½ V_i/ΔS_i, where the quadratic fit gives u and ∇u; and the line
    /// element there is ΔS_i (1 + κ_i δ), κ_i = ∇·n. None when the fit fails.
    fn on_surface(
        &self,
        i: usize,
        state: &State,
        kernel: &WendlandC2,
        convention: Convention,
    ) -> Option<f64> {
        let (nn, v) = (self.fields.surface[i].normal, state.mass[i] / state.rho[i]);
        let ds = self.chord(i, state).unwrap_or(v.sqrt());
        let delta = 0.5 * v / ds;
        let r = state.pos[i];
        let c = [r[0] + delta * nn[0], r[1] + delta * nn[1]];
        let q = quadratic_at(c, &self.sorted, &self.cells, kernel);
        if !q.ok {
            return None;
        }
        // (bounded: a lone or ragged surface particle can have a meaningless κ)
        let stretch = (1.0 + self.curvature(i, state, kernel) * delta).clamp(0.5, 1.5);
        Some(fs_integrand(&q.g, q.u, nn, convention) * ds * stretch)
    }

    /// The line element of surface particle `i` from its neighbours along the surface: half the
    /// sum of the chords to the nearest surface particle on either side (along the tangent).
    /// (The chord between the two as the normal instead of the detector's was tried: 2.7 → 3.0 %
    /// mismatch at ε 0.4, H/Δx 50.)
    fn chord(&self, i: usize, state: &State) -> Option<f64> {
        let n = state.len();
        let ni = self.fields.surface[i].normal;
        let t = [-ni[1], ni[0]];
        let (mut plus, mut minus) = (f64::INFINITY, f64::INFINITY);
        self.cells.for_each_neighbour(state.pos[i], |j, rij, r2| {
            if j == i || j >= n || !self.fields.surface[j].is_surface() {
                return;
            }
            let sj = -(t[0] * rij[0] + t[1] * rij[1]);
            // only neighbours more along the surface than across it
            if sj.abs() < 0.5 * r2.sqrt() {
                return;
            }
            if sj > 0.0 {
                plus = plus.min(r2);
            } else {
                minus = minus.min(r2);
            }
        });
        let v = state.mass[i] / state.rho[i];
        match (plus.is_finite(), minus.is_finite()) {
            (true, true) => Some(0.5 * (plus.sqrt() + minus.sqrt())),
            (true, false) => Some(0.5 * (plus.sqrt() + v.sqrt())),
            (false, true) => Some(0.5 * (minus.sqrt() + v.sqrt())),
            (false, false) => None,
        }
    }

    /// Curvature κ = ∇·n at surface particle `i` from the normals of the surface particles
    /// within the support: the least-squares slope of t·n_j against the arc coordinate
    /// s_j = t·(r_j − r_i), t the tangent (n_j·t = κ s_j on a circle of radius 1/κ). Zero where
    /// fewer than two other surface particles are in reach.
    fn curvature(&self, i: usize, state: &State, kernel: &WendlandC2) -> f64 {
        let n = state.len();
        let ni = self.fields.surface[i].normal;
        let t = [-ni[1], ni[0]];
        let (mut num, mut den, mut count) = (0.0, 0.0, 0);
        self.cells.for_each_neighbour(state.pos[i], |j, rij, r2| {
            if j == i || j >= n || !self.fields.surface[j].is_surface() {
                return;
            }
            let w = kernel.w(r2.sqrt());
            let sj = -(t[0] * rij[0] + t[1] * rij[1]);
            let nj = self.fields.surface[j].normal;
            num += w * sj * (t[0] * nj[0] + t[1] * nj[1]);
            den += w * sj * sj;
            count += 1;
        });
        if count < 2 || den <= 0.0 {
            0.0
        } else {
            num / den
        }
    }
}

/// Reusable storage of the diagnostics (independent of the scheme's workspace).
#[derive(Debug, Default)]
pub struct Diagnostics {
    ghosts: Ghosts,
    /// Cell list over the fluid particles and then the ghosts (`pos`).
    cells: CellList,
    pos: Vec<Vec2>,
    pub fields: ParticleFields,
    /// The cloud's point data in cell order, for the fused pass.
    sorted: CloudSorted,
}

impl Diagnostics {
    /// Evaluate MLS gradients, free-surface detection and the dissipation powers of `state`.
    ///
    /// The cloud holds the fluid particles, their periodic images (through the cell list) and the
    /// wall ghosts with the velocity the viscous term sees (-u at a no-slip wall), so that the wall
    /// boundary layer enters ⟨ω⟩ and wall-adjacent particles are not taken for free surface.
    pub fn evaluate(
        &mut self,
        scheme: &Scheme,
        state: &State,
        convention: Convention,
    ) -> Result<DissipationPowers, NeighbourError> {
        self.gather(scheme, state)?;
        self.fields_pass(scheme, state);
        Ok(self.powers(scheme, state, convention))
    }

    /// The cloud of fluid particles and wall ghosts in cell order, with its cell list.
    fn gather(&mut self, scheme: &Scheme, state: &State) -> Result<(), NeighbourError> {
        let kernel = scheme.kernel;
        let n = state.len();
        scheme.wall_ghosts(
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            scheme.wall_frame(state.t, state.rig),
            &mut self.cells,
            &mut self.ghosts,
        )?;
        self.pos.clear();
        self.pos.extend_from_slice(&state.pos);
        self.pos.extend_from_slice(&self.ghosts.pos);
        self.cells
            .build(&self.pos, &scheme.domain, kernel.support())?;
        // the cloud's data in cell order (positions wrapped into the box): velocity (the ghosts'
        // viscous one) and volume V = m/ρ
        let order = self.cells.order();
        let (g, cs) = (&self.ghosts, &mut self.sorted);
        cs.clear();
        for (k, &j) in order.iter().enumerate() {
            let q = self.cells.sorted_positions()[k];
            let (u, vol) = if j < n {
                (state.vel[j], state.mass[j] / state.rho[j])
            } else {
                let j = j - n;
                (g.vel_viscous[j], g.mass[j] / g.rho[j])
            };
            cs.push(q, u, vol);
        }
        Ok(())
    }

    /// The per-particle fields: MLS gradients, the free-surface detector, the second-order
    /// forms where the support is cut.
    fn fields_pass(&mut self, scheme: &Scheme, state: &State) {
        let (kernel, n) = (scheme.kernel, state.len());
        let rank = self.cells.rank();
        // One pass over the neighbours of each fluid particle for the MLS moments and the
        // detector's step 1, step 2 only for the candidates; in parallel over fixed chunks of the
        // particles, written in place into the per-particle fields.
        let (cs, cells) = (&self.sorted, &self.cells);
        let c = FusedConst::new(&kernel, cells.support2());
        let avx2 = scheme.simd.avx2();
        let fields = &mut self.fields;
        fields.gradient.resize(n, Gradient::default());
        fields.surface.resize(
            n,
            SurfaceInfo {
                lambda: 0.0,
                normal: [0.0, 0.0],
                class: Class::Interior,
            },
        );
        fields.gradient_q.resize(n, None);
        const CHUNK: usize = 256;
        fields
            .gradient
            .par_chunks_mut(CHUNK)
            .zip(fields.surface.par_chunks_mut(CHUNK))
            .zip(fields.gradient_q.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ch, ((gs, ss), ws))| {
                for (t, ((g, s), w)) in gs.iter_mut().zip(ss.iter_mut()).zip(ws).enumerate() {
                    let i = ch * CHUNK + t;
                    let k = rank[i];
                    let (mo, s1) = point_sums(k, cs, cells, &c, avx2);
                    *g = mo.gradient(kernel.h);
                    *s = classify(i, state.pos[i], &s1, cells, &kernel);
                    // the quadratic fit only where the support is cut (λ < 1): in the bulk the
                    // linear fit is already second order and the fit would cost 3× the pass
                    *w = if s.lambda < LAMBDA_QUADRATIC {
                        let q = quadratic_at(state.pos[i], cs, cells, &kernel);
                        q.ok.then(|| {
                            let (w, dv) = (q.g[1][0] - q.g[0][1], q.g[0][0] + q.g[1][1]);
                            [w, dv, strain_rate_squared(&q.g)]
                        })
                    } else {
                        g.ok.then_some([g.vorticity, g.div, strain_rate_squared(&g.g)])
                    };
                }
            });
    }

    /// The dissipation powers from the fields (eq. IV.35–IV.36, docs/theory.md §7.3–7.4), and
    /// each particle's terms of P_FS and P_{D+B}^Q.
    fn powers(
        &mut self,
        scheme: &Scheme,
        state: &State,
        convention: Convention,
    ) -> DissipationPowers {
        let (kernel, n) = (scheme.kernel, state.len());
        let mu = scheme.physics.mu;
        let mut out = DissipationPowers::default();
        let (mut fs_mls, mut fs_q, mut db_q) = (
            std::mem::take(&mut self.fields.p_fs_mls),
            std::mem::take(&mut self.fields.p_fs_q),
            std::mem::take(&mut self.fields.p_db_q),
        );
        db_q.clear();
        db_q.resize(n, 0.0);
        fs_mls.clear();
        fs_mls.resize(n, 0.0);
        fs_q.clear();
        fs_q.resize(n, 0.0);
        let f = &self.fields;
        for (i, (&g, &s)) in f.gradient.iter().zip(&f.surface).enumerate() {
            let v = state.mass[i] / state.rho[i];
            if g.ok {
                out.p_omega -= mu * g.vorticity * g.vorticity * v;
                out.p_bulk -= BULK_COEFFICIENT * mu * g.div * g.div * v;
            } else {
                out.n_mls_flagged += 1;
            }
            // the second-order enstrophy term (§7.3), the first-order value where the fit failed
            let [w, dv, dd] = match f.gradient_q[i] {
                Some(wd) => wd,
                None => {
                    out.n_quadratic_flagged += 1;
                    [g.vorticity, g.div, strain_rate_squared(&g.g)]
                }
            };
            out.p_omega_q -= mu * w * w * v;
            out.p_bulk_q -= BULK_COEFFICIENT * mu * dv * dv * v;
            db_q[i] = -(2.0 * dd + LAMBDA_OVER_MU * dv * dv) * mu * v;
            out.p_db_q += db_q[i];
            if s.is_surface() {
                out.n_surface += 1;
                if g.ok {
                    let (u, nn, ds) = (state.vel[i], s.normal, v.sqrt());
                    // eq. (IV.36), ΔS_k = V_k^{1/2} in 2D
                    let first = 2.0 * mu * fs_integrand(&g.g, u, nn, convention) * ds;
                    out.p_fs_mls += first;
                    fs_mls[i] = first;
                    fs_q[i] = match self.on_surface(i, state, &kernel, convention) {
                        Some(p) => 2.0 * mu * p,
                        None => {
                            out.n_quadratic_flagged += 1;
                            first
                        }
                    };
                    out.p_fs_q += fs_q[i];
                }
            }
        }
        self.fields.p_fs_mls = fs_mls;
        self.fields.p_fs_q = fs_q;
        self.fields.p_db_q = db_q;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::free_surface::detect_at;
    use super::super::mls::{Cloud, gradient_at};
    use super::*;
    use crate::apps::standing_wave::StandingWave;
    use crate::test_util::lcg;

    /// The standing wave at 24 particles per wavelength, its particles jittered by up to 0.15 Δx
    /// (a disordered cloud, a ragged surface) and a non-linear velocity field added.
    fn disordered_wave(seed: u64) -> (crate::case::Setup, State) {
        let setup = StandingWave::new(125.0, 0.1, 24)
            .case()
            .unwrap()
            .build()
            .unwrap();
        let mut state = setup.state.clone();
        let dx = 1.0 / 24.0;
        let mut s = seed;
        for (p, u) in state.pos.iter_mut().zip(state.vel.iter_mut()) {
            p[0] += 0.3 * dx * (lcg(&mut s) - 0.5);
            p[1] += 0.3 * dx * (lcg(&mut s) - 0.5);
            *u = [u[0] + (3.0 * p[1]).sin(), u[1] + p[0] * p[0]];
        }
        (setup, state)
    }

    /// The fused, vectorised pass gives, particle by particle, what the plain point-by-point
    /// MLS gradient and free-surface detector give on the same cloud (periodic images, wall
    /// ghosts, a disordered free surface), to round-off.
    #[test]
    fn fused_pass_matches_the_plain_point_by_point_evaluation() {
        let (setup, state) = disordered_wave(7);
        let mut d = Diagnostics::default();
        let powers = d
            .evaluate(&setup.scheme, &state, Convention::Standard)
            .unwrap();
        assert!(powers.n_surface > 20 && powers.n_mls_flagged == 0);
        let kernel = setup.scheme.kernel;
        // the same cloud as plain arrays: fluid particles, then the ghosts
        let g = &d.ghosts;
        let vel: Vec<Vec2> = state.vel.iter().chain(&g.vel_viscous).copied().collect();
        let vol: Vec<f64> = (state.mass.iter().zip(&state.rho))
            .chain(g.mass.iter().zip(&g.rho))
            .map(|(m, r)| m / r)
            .collect();
        let cloud = Cloud {
            pos: &d.pos,
            vel: &vel,
            vol: &vol,
            cells: &d.cells,
        };
        let scale = d
            .fields
            .gradient
            .iter()
            .flat_map(|g| g.g.iter().flatten())
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let mut candidates = 0;
        for i in 0..state.len() {
            let (g, f) = (d.fields.gradient[i], d.fields.surface[i]);
            let (gr, fr) = (
                gradient_at(i, &cloud, &kernel),
                detect_at(i, &cloud, &kernel),
            );
            assert!(g.ok && gr.ok);
            for (a, b) in g.g.iter().flatten().zip(gr.g.iter().flatten()) {
                assert!(
                    (a - b).abs() < 1e-11 * scale,
                    "particle {i}: {g:?} vs {gr:?}"
                );
            }
            assert!((g.condition - gr.condition).abs() < 1e-10 * gr.condition);
            assert!((f.lambda - fr.lambda).abs() < 1e-12, "particle {i}");
            assert_eq!(f.class, fr.class, "particle {i}");
            for a in 0..2 {
                assert!((f.normal[a] - fr.normal[a]).abs() < 1e-10, "particle {i}");
            }
            candidates += (f.class == Class::CandidateInterior) as usize;
        }
        assert!(candidates > 0, "the step-2 scan was not exercised");
    }

    /// The AVX2 form of the fused pass gives bitwise the sums of the baseline form, point by
    /// point, on a disordered cloud with periodic images and wall ghosts (on a CPU with AVX2;
    /// elsewhere only the baseline form runs and there is nothing to compare).
    #[test]
    fn avx2_form_of_the_fused_pass_is_bitwise_the_baseline() {
        if !crate::lanes::avx2_available() {
            eprintln!("no AVX2 form on this CPU: nothing to compare");
            return;
        }
        let (setup, state) = disordered_wave(11);
        let mut d = Diagnostics::default();
        d.evaluate(&setup.scheme, &state, Convention::Standard)
            .unwrap();
        let c = FusedConst::new(&setup.scheme.kernel, d.cells.support2());
        for i in 0..state.len() {
            let k = d.cells.rank()[i];
            let base = point_sums(k, &d.sorted, &d.cells, &c, false);
            let fast = point_sums(k, &d.sorted, &d.cells, &c, true);
            // (Debug prints the shortest exact form of each f64: equal strings, equal bits)
            assert_eq!(format!("{base:?}"), format!("{fast:?}"), "particle {i}");
        }
    }
}
