//! The fluid's constitutive relations, written once for every site that needs them (the scheme,
//! the wall models, the initial state): the linear equation of state of a weakly-compressible
//! fluid and its inverse (paper eq. II.2).

/// Linear state equation p = c0² (ρ - ρ0)   (paper eq. II.2).
#[inline(always)]
pub fn pressure(c0: f64, rho0: f64, rho: f64) -> f64 {
    c0 * c0 * (rho - rho0)
}

/// Density from pressure, ρ = ρ0 + p/c0² (the inverse of [`pressure`], paper eq. II.2).
#[inline(always)]
pub fn density(c0: f64, rho0: f64, p: f64) -> f64 {
    rho0 + p / (c0 * c0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_inverts_pressure() {
        for &(c0, rho0, rho) in &[(10.0, 1.0, 1.003), (14.0, 1000.0, 998.5)] {
            let p = pressure(c0, rho0, rho);
            assert!((density(c0, rho0, p) - rho).abs() <= 1e-15 * rho);
        }
    }
}
