//! Method 1 of the linear reference (docs/theory.md §9.2, method (b)): the Laplace
//! transform, exact in y, for the irrotational start (numerical Bromwich inversion on a parabolic
//! contour, with the damped pole pair subtracted and inverted exactly from its residue), and the
//! exact evolution of the damped finite-depth mode for the normal-mode start.
//!
//! y integrals use Gauss–Legendre panels graded to 2e-6 H at both walls; the time integrals of
//! P_ω and P_D use Gauss–Legendre (4 nodes) per output interval, the first interval mapped by
//! t = Δt τ² (P behaves like √t or 1/√t there). The normal-mode series is analytic in t.

use super::mode::Layer;
use super::quadrature::{gauss_legendre, graded_rule};
use super::{Series, Start};
use nalgebra::Vector4;
use num_complex::Complex64 as C;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Contour parameters (docs/theory.md §9.2): s = μ(1 + iu)², μ = 0.26 N_c/t, u = j·3/N_c, |j| ≤ N_c.
const N_CONTOUR: usize = 20;

/// The velocity fields and elevation at one instant, on the quadrature nodes (A = 1).
struct Fields {
    v: Vec<f64>,
    vp: Vec<f64>,
    vpp: Vec<f64>,
    a: f64,
}

/// Quadratic outputs at one instant (per wavelength, ρ = 1, A = 1).
#[derive(Debug, Clone, Copy, Default)]
struct Instant {
    e_k: f64,
    e_p: f64,
    p_omega: f64,
    p_d: f64,
}

struct Setup {
    layer: Layer,
    y: Vec<f64>,
    w: Vec<f64>,
    /// e^{k(y-H)} and e^{-ky} at the nodes (independent of s).
    ep: Vec<(f64, f64)>,
    s1: C,
    /// Residue of V̂ (value, 1st, 2nd derivative) at s1 on the nodes, and of â.
    res: Vec<[C; 3]>,
    res_a: C,
    v0p: f64,
}

impl Setup {
    fn new(layer: Layer) -> Result<Self, super::RootError> {
        let (y, w) = graded_rule(layer.depth, 2e-6 * layer.depth, 12);
        let k = layer.k;
        let h = layer.depth;
        let ep = y
            .iter()
            .map(|&y| ((k * (y - h)).exp(), (-k * y).exp()))
            .collect();
        let s1 = layer.root()?;
        let omega0 = (layer.g * k * (k * h).tanh()).sqrt();
        // IC-I: V0 = ω0 sinh(ky)/sinh(kH), so V0'(H) = ω0 k coth(kH), a0 = 0
        let v0p = omega0 * k / (k * h).tanh();
        let r = layer.rhs(s1, v0p, 0.0);
        let rb = layer.residue(s1, &r);
        let m1 = layer.m(s1);
        let res = y
            .iter()
            .map(|&yy| {
                let b = layer.basis(m1, yy);
                [dot(&b[0], &rb), dot(&b[1], &rb), dot(&b[2], &rb)]
            })
            .collect();
        let bh = layer.basis(m1, h);
        let res_a = dot(&bh[0], &rb) / s1;
        Ok(Self {
            layer,
            y,
            w,
            ep,
            s1,
            res,
            res_a,
            v0p,
        })
    }

    /// Bromwich inversion of the irrotational start at t > 0.
    fn invert(&self, t: f64) -> Fields {
        let n = self.y.len();
        let mut acc = vec![[C::new(0.0, 0.0); 3]; n];
        let mut acc_a = C::new(0.0, 0.0);
        let nc = N_CONTOUR as f64;
        let mu = 0.26 * nc / t;
        let hstep = 3.0 / nc;
        let (s1, s1c) = (self.s1, self.s1.conj());
        let lay = &self.layer;
        let (k, depth) = (lay.k, lay.depth);
        for j in -(N_CONTOUR as isize)..=(N_CONTOUR as isize) {
            let u = j as f64 * hstep;
            let z = C::new(1.0, u);
            let s = mu * z * z;
            let ds = C::new(0.0, 2.0 * mu) * z;
            // c = h/(2πi) e^{st} s'(u)
            let c = (s * t).exp() * ds * (hstep / (2.0 * PI)) / C::new(0.0, 1.0);
            let m = lay.m(s);
            let Some(b) = lay.matrix(s).lu().solve(&lay.rhs(s, self.v0p, 0.0)) else {
                continue;
            };
            let p1 = 1.0 / (s - s1);
            let p2 = 1.0 / (s - s1c);
            let kc = C::new(k, 0.0);
            for (i, &yy) in self.y.iter().enumerate() {
                let (e1, e2) = self.ep[i];
                let e3 = (m * (yy - depth)).exp();
                let e4 = (-m * yy).exp();
                let v = b[0] * e1 + b[1] * e2 + b[2] * e3 + b[3] * e4;
                let vp = kc * (b[0] * e1 - b[1] * e2) + m * (b[2] * e3 - b[3] * e4);
                let vpp = kc * kc * (b[0] * e1 + b[1] * e2) + m * m * (b[2] * e3 + b[3] * e4);
                let r = &self.res[i];
                let f = [v, vp, vpp];
                for q in 0..3 {
                    let reg = f[q] - r[q] * p1 - r[q].conj() * p2;
                    acc[i][q] += c * reg;
                }
            }
            let bh = lay.basis(m, depth);
            let ah = dot(&bh[0], &b) / s;
            let ah_reg = ah - self.res_a * p1 - self.res_a.conj() * p2;
            acc_a += c * ah_reg;
        }
        let es = (self.s1 * t).exp();
        let mut out = Fields {
            v: Vec::with_capacity(n),
            vp: Vec::with_capacity(n),
            vpp: Vec::with_capacity(n),
            a: acc_a.re + 2.0 * (self.res_a * es).re,
        };
        for i in 0..n {
            let r = &self.res[i];
            out.v.push(acc[i][0].re + 2.0 * (r[0] * es).re);
            out.vp.push(acc[i][1].re + 2.0 * (r[1] * es).re);
            out.vpp.push(acc[i][2].re + 2.0 * (r[2] * es).re);
        }
        out
    }

    /// The irrotational initial field itself (t = 0).
    fn initial(&self) -> Fields {
        let lay = &self.layer;
        let (k, h) = (lay.k, lay.depth);
        let omega0 = (lay.g * k * (k * h).tanh()).sqrt();
        let sh = (k * h).sinh();
        Fields {
            v: self
                .y
                .iter()
                .map(|y| omega0 * (k * y).sinh() / sh)
                .collect(),
            vp: self
                .y
                .iter()
                .map(|y| omega0 * k * (k * y).cosh() / sh)
                .collect(),
            vpp: self
                .y
                .iter()
                .map(|y| omega0 * k * k * (k * y).sinh() / sh)
                .collect(),
            a: 0.0,
        }
    }

    fn instant(&self, f: &Fields) -> Instant {
        let lay = &self.layer;
        let (k, nu) = (lay.k, lay.nu);
        let l = 2.0 * PI / k;
        let mut out = Instant {
            e_p: 0.25 * l * lay.g * f.a * f.a,
            ..Instant::default()
        };
        for i in 0..self.y.len() {
            let (v, vp, vpp, w) = (f.v[i], f.vp[i], f.vpp[i], self.w[i]);
            let u = -vp / k;
            let om = (vpp - k * k * v) / k;
            out.e_k += 0.25 * l * w * (u * u + v * v);
            out.p_omega -= 0.5 * nu * l * w * om * om;
            let sh = vpp / k + k * v;
            out.p_d -= 0.5 * nu * l * w * (4.0 * vp * vp + sh * sh);
        }
        out
    }
}

fn dot(a: &[C; 4], b: &Vector4<C>) -> C {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Irrotational start by Bromwich inversion, on t_n = n dt, n = 0..=steps.
fn irrotational(layer: Layer, dt: f64, steps: usize) -> Result<Series, super::RootError> {
    let st = Setup::new(layer)?;
    let (gx, gw) = gauss_legendre(4);
    // per interval: end-point instant and the GL-4 integrals of P_ω and P_D
    let per: Vec<(Instant, f64, f64)> = (1..=steps)
        .into_par_iter()
        .map(|n| {
            let (t0, t1) = ((n - 1) as f64 * dt, n as f64 * dt);
            let (mut io, mut id) = (0.0, 0.0);
            for (x, w) in gx.iter().zip(&gw) {
                let tau = 0.5 * (x + 1.0);
                let (t, jac) = if n == 1 {
                    (dt * tau * tau, dt * 2.0 * tau * 0.5 * w) // t = Δt τ²
                } else {
                    (t0 + tau * dt, 0.5 * w * dt)
                };
                let p = st.instant(&st.invert(t));
                io += jac * p.p_omega;
                id += jac * p.p_d;
            }
            (st.instant(&st.invert(t1)), io, id)
        })
        .collect();
    let i0 = st.instant(&st.initial());
    Ok(assemble(dt, i0, &per))
}

fn assemble(dt: f64, i0: Instant, per: &[(Instant, f64, f64)]) -> Series {
    let e0 = i0.e_k + i0.e_p;
    let mut s = Series::default();
    let (mut dom, mut dd) = (0.0, 0.0);
    s.push(0.0, i0.e_k / e0, i0.e_p / e0, 0.0, 0.0);
    for (n, (inst, io, id)) in per.iter().enumerate() {
        dom += io;
        dd += id;
        s.push(
            (n + 1) as f64 * dt,
            inst.e_k / e0,
            inst.e_p / e0,
            dom / e0,
            (dd - dom) / e0,
        );
    }
    s
}

/// The damped finite-depth mode with a(0) = 0, evolved exactly: every quadratic quantity is
/// e^{2σt} α + Re(β e^{2 s1 t}), and its time integral is closed-form.
fn normal_mode(layer: Layer, dt: f64, steps: usize) -> Result<Series, super::RootError> {
    let s1 = layer.root()?;
    let (psi, _) = layer.null_vectors(s1);
    let (y, w) = graded_rule(layer.depth, 2e-6 * layer.depth, 12);
    let (k, nu, depth) = (layer.k, layer.nu, layer.depth);
    let l = 2.0 * PI / k;
    let m1 = layer.m(s1);
    let vh = dot(&layer.basis(m1, depth)[0], &psi);
    // c such that a(0) = Re(c V(H)/s1) = 0
    let c = C::new(0.0, 1.0) * s1 / vh;
    // α and β of E_K, P_ω, P_D (X² = ½|cχ|² e^{2σt} + ½ Re((cχ)² e^{2 s1 t}))
    let mut ak = 0.0;
    let mut bk = C::new(0.0, 0.0);
    let mut ao = 0.0;
    let mut bo = C::new(0.0, 0.0);
    let mut ad = 0.0;
    let mut bd = C::new(0.0, 0.0);
    for (yy, ww) in y.iter().zip(&w) {
        let b = layer.basis(m1, *yy);
        let v = c * dot(&b[0], &psi);
        let vp = c * dot(&b[1], &psi);
        let vpp = c * dot(&b[2], &psi);
        let u = -vp / k;
        let om = (vpp - k * k * v) / k;
        let sh = vpp / k + k * v;
        ak += 0.25 * l * ww * 0.5 * (u.norm_sqr() + v.norm_sqr());
        bk += 0.25 * l * ww * 0.5 * (u * u + v * v);
        ao -= 0.5 * nu * l * ww * 0.5 * om.norm_sqr();
        bo -= 0.5 * nu * l * ww * 0.5 * om * om;
        ad -= 0.5 * nu * l * ww * 0.5 * (4.0 * vp.norm_sqr() + sh.norm_sqr());
        bd -= 0.5 * nu * l * ww * 0.5 * (4.0 * vp * vp + sh * sh);
    }
    let ca = c * vh / s1; // a(t) = Re(ca e^{s1 t})
    let sig = s1.re;
    let quad = |a: f64, b: C, t: f64| a * (2.0 * sig * t).exp() + (b * (2.0 * s1 * t).exp()).re;
    let integral = |a: f64, b: C, t: f64| {
        a * ((2.0 * sig * t).exp() - 1.0) / (2.0 * sig)
            + (b * ((2.0 * s1 * t).exp() - 1.0) / (2.0 * s1)).re
    };
    let e0 = quad(ak, bk, 0.0);
    let mut s = Series::default();
    for n in 0..=steps {
        let t = n as f64 * dt;
        let a = (ca * (s1 * t).exp()).re;
        let ep = 0.25 * l * layer.g * a * a;
        let dom = integral(ao, bo, t);
        let dd = integral(ad, bd, t);
        s.push(t, quad(ak, bk, t) / e0, ep / e0, dom / e0, (dd - dom) / e0);
    }
    Ok(s)
}

/// Method 1 series for `start` on t_n = n dt, n = 0..=steps.
pub fn series(
    layer: Layer,
    start: Start,
    dt: f64,
    steps: usize,
) -> Result<Series, super::RootError> {
    match start {
        Start::Irrotational => irrotational(layer, dt, steps),
        Start::NormalMode => normal_mode(layer, dt, steps),
    }
}
