//! The ledger of budget terms: every power that the scheme, the wall models or a moving tank
//! exchange with the fluid, declared once (docs/theory.md §5). One [`Budget`] holds a value per
//! term: the powers P_X of one evaluation (`scheme::Powers::budget`) and their time integrals
//! ΔE_X = ∫ P_X dt (paper eq. IV.34; `State::acc`), advanced by the RK4 stages with one `axpy`.
//! Each term says which closure it enters ([`Term`]), so the residuals, the summary's final
//! energies and the columns' names are read from here.
//!
//! A new term is one line of [`ledger!`]'s invocation below plus its physics (the pass that
//! adds its power to `Powers::budget`); its energy and power columns are then required in
//! `records` (a test fails until they are placed).

use serde::{Deserialize, Serialize};

/// What the ledger knows of one term.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Term {
    /// The field of [`Budget`].
    pub key: &'static str,
    /// Its integral's column in energy.csv and its key in summary.json.
    pub energy: &'static str,
    /// Its power's column in energy.csv.
    pub power: &'static str,
    /// What the integral is, with its equation.
    pub meaning: &'static str,
    /// Subtracted in the tank-frame closure E_K + ΔE_P + ΔE_C − Σ ΔE_X = E_M0 (eq. IV.33, 10.2).
    pub mechanical: bool,
    /// Subtracted in the internal-energy closure E_K + ΔE_P + E_I − Σ ΔE_X = E_M0 (eq. IV.32).
    pub internal: bool,
    /// Whether the term is physics or the scheme's numerics (docs/theory.md §5.6).
    pub class: Class,
    /// Its name in summary.json's `losses` (what the liquid lost to it, −ΔE_X).
    pub lost_as: &'static str,
    /// A term of a model that is off by default, written (its columns, its final energy, its
    /// part of the losses) only where the model is on: exactly 0 otherwise.
    pub optional: bool,
}

impl Term {
    /// What the liquid loses to viscosity, the walls or δ-SPH (a physical or a numerical term):
    /// the loss of the lab-frame closure (eq. 10.5, 10.8), and what the energy-gain check adds
    /// back to the residual.
    pub const fn is_loss(&self) -> bool {
        matches!(
            self.class,
            Class::Physical | Class::Modelled | Class::Numerical
        )
    }

    /// Whether the term is written where its integral is `v`: always, unless it is an
    /// optional model's term that is off (exactly 0).
    pub fn written(&self, v: f64) -> bool {
        !self.optional || v != 0.0
    }
}

/// What a term is, for the split of the energy lost into physics and numerics
/// (docs/theory.md §5.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// A physical dissipation of the continuum equations (viscosity).
    Physical,
    /// A part of a physical term (the walls' share of the viscous dissipation).
    PhysicalPart,
    /// A model of physics the resolution does not carry (δ-LES-SPH's sub-grid dissipation):
    /// counted with the physical terms, named apart.
    Modelled,
    /// The scheme's own: a term the continuum equations do not have (δ-SPH's density diffusion,
    /// the wall model's pressure work on the fluid).
    Numerical,
    /// An exchange with something outside the liquid (a moving tank, a rig) or a state function
    /// (the compressible energy): not a loss.
    Exchange,
}

macro_rules! ledger {
    (@optional optional) => {
        true
    };
    (@optional) => {
        false
    };
    ($($(#[doc = $doc:literal])* $key:ident: $energy:literal, $power:literal,
       mechanical $m:literal, internal $i:literal, $class:ident $lost:literal
       $(, $opt:ident)?;)*) => {
        /// One value per budget term (a power or its integral), in the ledger's order.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct Budget {
            $($(#[doc = $doc])* pub $key: f64,)*
        }

        impl Budget {
            /// The terms, in the order of the fields.
            pub const TERMS: [Term; [$(stringify!($key)),*].len()] = [$(Term {
                key: stringify!($key),
                energy: $energy,
                power: $power,
                meaning: concat!($($doc),*),
                mechanical: $m,
                internal: $i,
                class: Class::$class,
                lost_as: $lost,
                optional: ledger!(@optional $($opt)?),
            }),*];

            /// self += w p, term by term (an RK4 stage's weight, a step's dt/6).
            #[inline(always)]
            pub fn axpy(&mut self, w: f64, p: &Budget) {
                $(self.$key += w * p.$key;)*
            }

            /// self += p, term by term (a reduction over particles or threads).
            #[inline(always)]
            pub fn add(&mut self, p: &Budget) {
                $(self.$key += p.$key;)*
            }

            /// The values in the order of [`Budget::TERMS`].
            pub fn values(&self) -> [f64; Budget::TERMS.len()] {
                [$(self.$key),*]
            }

            /// The budget of values in the order of [`Budget::TERMS`].
            pub fn from_values(v: [f64; Budget::TERMS.len()]) -> Budget {
                let [$($key),*] = v;
                Budget { $($key),* }
            }
        }
    };
}

// The order is that of the closures' sums (IV.33: ΔE_{D+B}, ΔE_wall, ΔE_δ, ΔE_ext), so that
// every residual is the sum it has always been, bit for bit; and of the checkpoint's fields.
ledger! {
    /// ∫P_{D+B} dt ≤ 0, the viscous dissipation, wall viscous part included (IV.28, IV.34).
    db: "dE_DB", "P_DB", mechanical true, internal false, Physical "viscous";
    /// ∫P_visc,wall dt ≤ 0, the wall part of dE_DB (docs/theory.md §5.1).
    visc_wall: "dE_visc_wall", "P_visc_wall", mechanical false, internal false, PhysicalPart "viscous_at_walls";
    /// ∫P_wall,p dt, the wall pressure work (docs/theory.md §3.2, §3.3).
    wall: "dE_wall", "P_wall", mechanical true, internal true, Numerical "wall_pressure_work";
    /// ∫P_C dt, the compressible power integrated in time (compare with the state function ΔE_C, IV.30).
    c: "dE_C_int", "P_C", mechanical false, internal false, Exchange "compressible";
    /// ∫P_δ dt, the δ-SPH density diffusion's work (docs/theory.md §0.4).
    delta: "dE_delta", "P_delta", mechanical true, internal true, Numerical "delta_sph";
    /// ∫P_ext dt, the work of a moving tank's body force in the tank frame (eq. 10.2).
    ext: "dE_ext", "P_ext", mechanical true, internal true, Exchange "body_force";
    /// ∫P_tank dt, the work the tank does on the fluid in the lab (eq. 10.4).
    tank: "W_tank", "P_tank", mechanical false, internal false, Exchange "tank";
    /// ∫(F^ext Ẋ − c_s Ẋ²) dt, the work of a rig's external force and damper on its structure (eq. 10.7).
    rig: "W_rig", "P_rig", mechanical false, internal false, Exchange "rig";
    /// ∫P_SGS dt ≤ 0, δ-LES-SPH's sub-grid (eddy-viscosity) dissipation (docs/theory.md §0.5).
    sgs: "dE_SGS", "P_SGS", mechanical true, internal false, Modelled "sub_grid", optional;
    /// ∫P_faces dt ≤ 0, the friction of the tank's front and back faces on a 2D flow (docs/theory.md §3.6).
    faces: "dE_faces", "P_faces", mechanical true, internal false, Modelled "faces", optional;
}

impl Budget {
    /// The index of the term `key` in [`Budget::TERMS`].
    pub const fn index(key: &str) -> usize {
        let mut k = 0;
        while k < Budget::TERMS.len() {
            if const_eq(Budget::TERMS[k].key, key) {
                return k;
            }
            k += 1;
        }
        panic!("no such budget term")
    }

    /// The term `key`.
    pub const fn term(key: &str) -> &'static Term {
        &Budget::TERMS[Budget::index(key)]
    }

    /// `start` − Σ ΔE_X over the terms `which` selects, in the ledger's order (a closure's
    /// left-hand side, eq. IV.32–IV.33 and 10.5).
    #[inline]
    pub fn less(&self, start: f64, which: fn(&Term) -> bool) -> f64 {
        let mut s = start;
        for (t, v) in Budget::TERMS.iter().zip(self.values()) {
            if which(t) {
                s -= v;
            }
        }
        s
    }
}

const fn const_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut k = 0;
    while k < a.len() {
        if a[k] != b[k] {
            return false;
        }
        k += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closures_subtract_the_terms_in_their_equations_order() {
        let b = Budget {
            db: 0.5,
            visc_wall: 7.0,
            wall: 0.25,
            c: 9.0,
            delta: 0.125,
            ext: 1.0,
            tank: 11.0,
            rig: 13.0,
            sgs: 0.0625,
            faces: 0.03125,
        };
        // IV.33 as written: start − ΔE_DB − ΔE_wall − ΔE_δ − ΔE_ext (− ΔE_SGS, §0.5)
        let s = 3.0;
        assert_eq!(
            b.less(s, |t| t.mechanical).to_bits(),
            (s - b.db - b.wall - b.delta - b.ext - b.sgs - b.faces).to_bits()
        );
        assert_eq!(
            b.less(s, |t| t.internal).to_bits(),
            (s - b.wall - b.delta - b.ext).to_bits()
        );
        assert_eq!(
            b.less(s, |t| t.is_loss()).to_bits(),
            (s - b.db - b.wall - b.delta - b.sgs - b.faces).to_bits()
        );
        let mut a = Budget::default();
        a.axpy(2.0, &b);
        a.add(&b);
        assert_eq!(a.values().map(|v| v / 3.0), b.values());
        assert_eq!(Budget::term("delta").energy, "dE_delta");
        let keys: Vec<&str> = Budget::TERMS.iter().map(|t| t.key).collect();
        assert_eq!(
            keys,
            [
                "db",
                "visc_wall",
                "wall",
                "c",
                "delta",
                "ext",
                "tank",
                "rig",
                "sgs",
                "faces"
            ]
        );
    }
}
