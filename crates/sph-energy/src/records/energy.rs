//! The rows of `energy.csv`: the paper's columns, the extras of cases with walls or δ-SPH, a
//! tank's, the decomposition's; their column tables, the writer's cells and the reader.

use super::{Column, missing};
use crate::diagnostics::dissipation::{Dec, fs_by_subtraction, fs_by_subtraction_q};
use crate::ledger::{Budget, Term};
use crate::output::read_csv;
use std::path::Path;

// The ledger's terms, whose names and meanings the column tables read.
const DB: &Term = Budget::term("db");
const VISC_WALL: &Term = Budget::term("visc_wall");
const WALL: &Term = Budget::term("wall");
const C: &Term = Budget::term("c");
const DELTA: &Term = Budget::term("delta");
const EXT: &Term = Budget::term("ext");
const TANK: &Term = Budget::term("tank");
const RIG: &Term = Budget::term("rig");
const SGS: &Term = Budget::term("sgs");
const FACES: &Term = Budget::term("faces");

/// One row of `energy.csv` (energies are changes since t = 0 except E_K and E_I).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyRow {
    pub t: f64,
    pub e_k: f64,
    pub e_p: f64,
    pub e_c: f64,
    pub e_i: f64,
    pub de_db: f64,
    pub de_wall: f64,
    pub residual: f64,
    pub e_m: f64,
    pub residual_internal: f64,
    pub de_visc_wall: f64,
    pub de_c_int: f64,
    pub p_db: f64,
    pub p_c: f64,
    pub p_wall: f64,
    pub max_mach: f64,
    pub max_density_deviation: f64,
    /// The columns of cases with walls of a chosen model or δ-SPH ([`EXTRAS_COLUMNS`]).
    pub extras: Option<ExtrasRow>,
    /// The columns of a case with a `[tank]` table ([`TANK_COLUMNS`]).
    pub tank: Option<TankRow>,
    /// The decomposition's columns, where it was evaluated.
    pub decomposition: Option<DecompositionRow>,
    /// ΔE_w, the energy the conserving walls hold (docs/theory.md §3.5), with those walls.
    pub held: Option<HeldRow>,
    /// The sub-grid term of δ-LES-SPH (docs/theory.md §0.5), with the closure.
    pub les: Option<LesRow>,
    /// The front and back faces' friction (docs/theory.md §3.6), with a `[faces]` table.
    pub faces: Option<FacesRow>,
}

/// The columns of a case with the front and back faces' friction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FacesRow {
    pub de_faces: f64,
    pub p_faces: f64,
}

/// The faces' columns, in file order after the closure's.
pub const FACES_COLUMNS: &[Column<FacesRow>] = columns![FacesRow;
    (FACES.energy) => de_faces, "energy", (FACES.meaning);
    (FACES.power) => p_faces, "power", "P_faces = -Σ m λ |u|² at t, the faces' friction power";
];

/// The columns of a case with the δ-LES-SPH closure.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LesRow {
    pub de_sgs: f64,
    pub p_sgs: f64,
}

/// The closure's columns, in file order after the conserving walls'.
pub const LES_COLUMNS: &[Column<LesRow>] = columns![LesRow;
    (SGS.energy) => de_sgs, "energy", (SGS.meaning);
    (SGS.power) => p_sgs, "power", "P_SGS = Σ m u·a^SGS at t, the eddy viscosity's power";
];

/// The column of a case whose dummy walls have the conserving pressure pair.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeldRow {
    pub de_w: f64,
}

/// The conserving walls' column, in file order after the tank's.
pub const HELD_COLUMNS: &[Column<HeldRow>] = columns![HeldRow;
    "dE_w" => de_w, "energy", "E_w - E_w(0), the energy the conserving walls hold (docs/theory.md §3.5): dE_wall + dE_w is what the wall model took and did not hold";
];

/// The tank's columns of `energy.csv` (docs/theory.md §10): its motion, what it feels and the
/// powers of the moving frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TankRow {
    pub x: f64,
    pub z: f64,
    pub theta: f64,
    pub u: f64,
    pub w: f64,
    pub omega: f64,
    pub a_x: f64,
    pub a_z: f64,
    pub f_x: f64,
    pub f_z: f64,
    pub moment: f64,
    pub p_ext: f64,
    pub de_ext: f64,
    pub p_tank: f64,
    pub w_tank: f64,
    pub de_rig: f64,
    pub w_rig: f64,
    pub de_m_lab: f64,
    pub residual_lab: f64,
    pub p_rig: f64,
}

/// The tank's columns, in file order after the extras.
pub const TANK_COLUMNS: &[Column<TankRow>] = columns![TankRow;
    "tank_x" => x, "length", "x_O(t) - x_O(0), the tank's surge (or the rig's sway X)";
    "tank_z" => z, "length", "z_O(t) - z_O(0), the tank's heave";
    "tank_theta" => theta, "rad", "roll angle θ, positive from x towards z";
    "tank_u" => u, "velocity", "dx_O/dt";
    "tank_w" => w, "velocity", "dz_O/dt";
    "tank_omega" => omega, "1/time", "dθ/dt";
    "tank_ax" => a_x, "acceleration", "d²x_O/dt²";
    "tank_az" => a_z, "acceleration", "d²z_O/dt²";
    "F_x" => f_x, "force", "the fluid's force on the tank, lab x (10.3)";
    "F_z" => f_z, "force", "the fluid's force on the tank, lab z (10.3)";
    "M_O" => moment, "moment", "the fluid's moment on the tank about its reference point O (10.3)";
    (EXT.power) => p_ext, "power", "Σ m u·b, the power of the moving frame's body force (10.2)";
    (EXT.energy) => de_ext, "energy", (EXT.meaning);
    (TANK.power) => p_tank, "power", "-(F·V_O + M_O Ω), the power the tank gives the fluid in the lab (10.4)";
    (TANK.energy) => w_tank, "energy", (TANK.meaning);
    "dE_rig" => de_rig, "energy", "E_s - E_s(0) of the rig's structure (0 without a rig)";
    (RIG.energy) => w_rig, "energy", (RIG.meaning);
    "dE_M_lab" => de_m_lab, "energy", "ΔE_M with lab velocities and positions";
    "residual_lab" => residual_lab, "1", "the lab-frame closure (10.5, 10.8)/scale";
    (RIG.power) => p_rig, "power", "F_ext X' - c_s X'², the power of the rig's external force and damper (10.7)";
];

/// The columns of `energy.csv` written for a case with a `[walls]` or `[delta_sph]` table (the
/// paper's cases keep their files as they were).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExtrasRow {
    pub de_delta: f64,
    pub p_delta: f64,
    pub escaped: usize,
    pub p_visc_wall: f64,
}

/// The extra columns, in file order after [`ENERGY_COLUMNS`].
pub const EXTRAS_COLUMNS: &[Column<ExtrasRow>] = columns![ExtrasRow;
    (DELTA.energy) => de_delta, "energy", (DELTA.meaning);
    (DELTA.power) => p_delta, "power", "P_δ = Σ m (p/ρ²) D^δ at t";
    "escaped" => escaped as usize, "count", "fluid particles outside the fluid domain (through a wall, inside a solid, out of an open side)";
    (VISC_WALL.power) => p_visc_wall, "power", "P_visc,wall at t, the wall part of P_DB";
];

/// The decomposition's columns of an `energy.csv` row (docs/theory.md §7).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DecompositionRow {
    pub p_omega: f64,
    pub p_fs_mls: f64,
    pub p_fs_sub: f64,
    pub de_omega: f64,
    pub de_fs_mls: f64,
    pub de_fs_sub: f64,
    pub p_b_mls: f64,
    pub n_surface: usize,
    pub n_mls_flagged: usize,
    pub p_omega_q: f64,
    pub p_fs_q: f64,
    pub p_fs_sub_q: f64,
    pub de_omega_q: f64,
    pub de_fs_q: f64,
    pub de_fs_sub_q: f64,
    pub n_quadratic_flagged: usize,
    pub p_b_q: f64,
    pub de_b_q: f64,
    pub p_db_q: f64,
    pub de_db_q: f64,
}

impl DecompositionRow {
    /// The decomposition's columns at a row: the sample `s` (powers and their integrals) with
    /// the scheme's P_{D+B} and ΔE_{D+B} at the same time, from which the free-surface term is
    /// had by subtraction (eq. IV.37).
    pub fn new(p_db: f64, de_db: f64, s: &Dec) -> Self {
        Self {
            p_omega: s.p.p_omega,
            p_fs_mls: s.p.p_fs_mls,
            p_fs_sub: fs_by_subtraction(p_db, s.p.p_omega),
            de_omega: s.de_omega,
            de_fs_mls: s.de_fs_mls,
            de_fs_sub: fs_by_subtraction(de_db, s.de_omega),
            p_b_mls: s.p.p_bulk,
            n_surface: s.p.n_surface,
            n_mls_flagged: s.p.n_mls_flagged,
            p_omega_q: s.p.p_omega_q,
            p_fs_q: s.p.p_fs_q,
            p_fs_sub_q: fs_by_subtraction_q(p_db, s.p.p_omega_q, s.p.p_bulk_q),
            de_omega_q: s.de_omega_q,
            de_fs_q: s.de_fs_q,
            de_fs_sub_q: fs_by_subtraction_q(de_db, s.de_omega_q, s.de_b_q),
            n_quadratic_flagged: s.p.n_quadratic_flagged,
            p_b_q: s.p.p_bulk_q,
            de_b_q: s.de_b_q,
            p_db_q: s.p.p_db_q,
            de_db_q: s.de_db_q,
        }
    }
}

/// The columns of `energy.csv` without the decomposition, in file order.
pub const ENERGY_COLUMNS: &[Column<EnergyRow>] = columns![EnergyRow;
    "t" => t, "time", "time";
    "E_K" => e_k, "energy", "kinetic energy Σ ½ m |u|²";
    "E_P" => e_p, "energy", "ΔE_P = -Σ m g·(r - r0)";
    "E_C" => e_c, "energy", "ΔE_C, E_C = c0² Σ m [ln(ρ/ρ0) + ρ0/ρ - 1] (IV.30)";
    "E_I" => e_i, "energy", "internal energy Σ m e";
    (DB.energy) => de_db, "energy", (DB.meaning);
    (WALL.energy) => de_wall, "energy", (WALL.meaning);
    "residual" => residual, "1", "(E_K + E_P + E_C - dE_DB - dE_wall - dE_delta - dE_ext - dE_SGS - dE_faces - E_M0)/energy_scale (IV.33; energy_scale in summary.json)";
    "E_M" => e_m, "energy", "E_K + E_P";
    "residual_internal" => residual_internal, "1", "(E_K + E_P + E_I - dE_wall - dE_delta - dE_ext - E_M0)/energy_scale (IV.32)";
    (VISC_WALL.energy) => de_visc_wall, "energy", (VISC_WALL.meaning);
    (C.energy) => de_c_int, "energy", (C.meaning);
    (DB.power) => p_db, "power", "P_{D+B} at t";
    (C.power) => p_c, "power", "P_C at t";
    (WALL.power) => p_wall, "power", "P_wall,p at t";
    "max_mach" => max_mach, "1", "max |u|/c0";
    "max_density_deviation" => max_density_deviation, "1", "max |ρ - ρ0|/ρ0";
];

/// The decomposition's columns of `energy.csv`, in file order after [`ENERGY_COLUMNS`].
pub const DECOMPOSITION_COLUMNS: &[Column<DecompositionRow>] = columns![DecompositionRow;
    "P_omega" => p_omega, "power", "P_ω^MLS = -μ Σ ⟨ω⟩² V (IV.35)";
    "P_FS_mls" => p_fs_mls, "power", "P_FS^MLS over the free-surface particles (IV.36)";
    "P_FS_sub" => p_fs_sub, "power", "P_DB - P_omega (IV.37)";
    "dE_omega" => de_omega, "energy", "trapezoid integral of P_omega over the rows";
    "dE_FS_mls" => de_fs_mls, "energy", "trapezoid integral of P_FS_mls over the rows";
    "dE_FS_sub" => de_fs_sub, "energy", "dE_DB - dE_omega (IV.37)";
    "P_B_mls" => p_b_mls, "power", "-3μ Σ ⟨div u⟩² V (theory §0.3)";
    "n_surface" => n_surface as usize, "count", "free-surface particles found";
    "n_mls_flagged" => n_mls_flagged as usize, "count", "particles with an ill-conditioned MLS matrix";
    "P_omega_q" => p_omega_q, "power", "P_ω^Q, the vorticity of the quadratic MLS fit (theory §7.3)";
    "P_FS_q" => p_fs_q, "power", "P_FS^Q, the integral of IV.36 on the surface by the quadratic fit (theory §7.3)";
    "P_FS_sub_q" => p_fs_sub_q, "power", "P_DB - P_omega_q - P_B_q";
    "dE_omega_q" => de_omega_q, "energy", "trapezoid integral of P_omega_q over the rows";
    "dE_FS_q" => de_fs_q, "energy", "trapezoid integral of P_FS_q over the rows";
    "dE_FS_sub_q" => de_fs_sub_q, "energy", "dE_DB - dE_omega_q - dE_B_q";
    "n_quadratic_flagged" => n_quadratic_flagged as usize, "count", "quadratic fits that failed (first-order value used)";
    "P_B_q" => p_b_q, "power", "P_B^Q = -3μ Σ div_q² V, the bulk term with λ = μ (theory §0.3)";
    "dE_B_q" => de_b_q, "energy", "trapezoid integral of P_B_q over the rows";
    "P_DB_q" => p_db_q, "power", "-2μ Σ D:D V - λ Σ div² V by the second-order gradient: the continuum P_DB (theory §7.4)";
    "dE_DB_q" => de_db_q, "energy", "trapezoid integral of P_DB_q over the rows";
];

/// Decomposition columns added after the first release: a file without them still reads (NaN).
const LATER_DECOMPOSITION_COLUMNS: &[&str] = &[
    "P_omega_q",
    "P_FS_q",
    "P_FS_sub_q",
    "dE_omega_q",
    "dE_FS_q",
    "dE_FS_sub_q",
    "n_quadratic_flagged",
    "P_B_q",
    "dE_B_q",
    "P_DB_q",
    "dE_DB_q",
];

/// The optional column groups of a case's `energy.csv` (beside the decomposition's).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Groups {
    /// A `[walls]`, `[delta_sph]` or `[les]` table: [`EXTRAS_COLUMNS`].
    pub extras: bool,
    /// A `[tank]` table: [`TANK_COLUMNS`].
    pub tank: bool,
    /// Conserving dummy walls: [`HELD_COLUMNS`].
    pub held: bool,
    /// The δ-LES-SPH closure: [`LES_COLUMNS`].
    pub les: bool,
    /// The front and back faces' friction: [`FACES_COLUMNS`].
    pub faces: bool,
}

impl Groups {
    /// Every group.
    pub const ALL: Groups = Groups {
        extras: true,
        tank: true,
        held: true,
        les: true,
        faces: true,
    };
}

impl EnergyRow {
    /// The header of `energy.csv` with the groups `g`.
    pub fn header(g: Groups, decomposition: bool) -> Vec<&'static str> {
        let Groups {
            extras,
            tank,
            held,
            les,
            faces,
        } = g;
        let mut h: Vec<&str> = ENERGY_COLUMNS.iter().map(|c| c.name).collect();
        if extras {
            h.extend(EXTRAS_COLUMNS.iter().map(|c| c.name));
        }
        if tank {
            h.extend(TANK_COLUMNS.iter().map(|c| c.name));
        }
        if held {
            h.extend(HELD_COLUMNS.iter().map(|c| c.name));
        }
        if les {
            h.extend(LES_COLUMNS.iter().map(|c| c.name));
        }
        if faces {
            h.extend(FACES_COLUMNS.iter().map(|c| c.name));
        }
        if decomposition {
            h.extend(DECOMPOSITION_COLUMNS.iter().map(|c| c.name));
        }
        h
    }

    /// The row's cells in the order of [`EnergyRow::header`].
    pub fn cells(&self) -> Vec<String> {
        let mut v: Vec<String> = ENERGY_COLUMNS.iter().map(|c| c.cell(self)).collect();
        if let Some(x) = &self.extras {
            v.extend(EXTRAS_COLUMNS.iter().map(|c| c.cell(x)));
        }
        if let Some(x) = &self.tank {
            v.extend(TANK_COLUMNS.iter().map(|c| c.cell(x)));
        }
        if let Some(x) = &self.held {
            v.extend(HELD_COLUMNS.iter().map(|c| c.cell(x)));
        }
        if let Some(x) = &self.les {
            v.extend(LES_COLUMNS.iter().map(|c| c.cell(x)));
        }
        if let Some(x) = &self.faces {
            v.extend(FACES_COLUMNS.iter().map(|c| c.cell(x)));
        }
        if let Some(d) = &self.decomposition {
            v.extend(DECOMPOSITION_COLUMNS.iter().map(|c| c.cell(d)));
        }
        v
    }

    /// The value of the column `name`, if the row has it.
    pub fn value(&self, name: &str) -> Option<f64> {
        fn find<R>(cols: &[Column<R>], r: Option<&R>, name: &str) -> Option<f64> {
            let r = r?;
            cols.iter().find(|c| c.name == name).map(|c| (c.get)(r))
        }
        find(ENERGY_COLUMNS, Some(self), name)
            .or_else(|| find(EXTRAS_COLUMNS, self.extras.as_ref(), name))
            .or_else(|| find(TANK_COLUMNS, self.tank.as_ref(), name))
            .or_else(|| find(HELD_COLUMNS, self.held.as_ref(), name))
            .or_else(|| find(LES_COLUMNS, self.les.as_ref(), name))
            .or_else(|| find(FACES_COLUMNS, self.faces.as_ref(), name))
            .or_else(|| find(DECOMPOSITION_COLUMNS, self.decomposition.as_ref(), name))
    }

    /// The ledger's integrals ΔE_X of the row, from their columns (0 for a term whose columns
    /// the row does not have: δ-SPH without its table, a fixed tank's frame terms).
    pub fn budget(&self) -> Budget {
        Budget::from_values(Budget::TERMS.map(|t| self.value(t.energy).unwrap_or(0.0)))
    }

    /// The ledger's integrals with the wall term net of what the conserving walls hold
    /// (ΔE_wall + ΔE_w): what the wall model took and did not give back (the budget itself with
    /// other walls).
    pub fn budget_not_held(&self) -> Budget {
        let mut b = self.budget();
        b.wall += self.held.map_or(0.0, |h| h.de_w);
        b
    }

    /// Read `energy.csv` (with or without the decomposition's columns).
    pub fn read(path: &Path) -> std::io::Result<Vec<EnergyRow>> {
        let (header, rows) = read_csv(path)?;
        let idx = |name: &str| header.iter().position(|h| h == name);
        let base: Vec<Option<usize>> = ENERGY_COLUMNS.iter().map(|c| idx(c.name)).collect();
        if let Some(k) = base.iter().position(Option::is_none) {
            return Err(missing(path, ENERGY_COLUMNS[k].name));
        }
        let dec: Vec<Option<usize>> = DECOMPOSITION_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_dec = DECOMPOSITION_COLUMNS
            .iter()
            .zip(&dec)
            .all(|(c, k)| k.is_some() || LATER_DECOMPOSITION_COLUMNS.contains(&c.name));
        let ext: Vec<Option<usize>> = EXTRAS_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_ext = ext.iter().all(Option::is_some);
        let tnk: Vec<Option<usize>> = TANK_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_tank = tnk.iter().all(Option::is_some);
        let hld: Vec<Option<usize>> = HELD_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_held = hld.iter().all(Option::is_some);
        let les: Vec<Option<usize>> = LES_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_les = les.iter().all(Option::is_some);
        let fcs: Vec<Option<usize>> = FACES_COLUMNS.iter().map(|c| idx(c.name)).collect();
        let with_faces = fcs.iter().all(Option::is_some);
        Ok(rows
            .iter()
            .map(|r| {
                let mut row = EnergyRow::default();
                for (c, k) in ENERGY_COLUMNS.iter().zip(&base) {
                    (c.set)(&mut row, r[k.expect("checked")]);
                }
                if with_ext {
                    let mut x = ExtrasRow::default();
                    for (c, k) in EXTRAS_COLUMNS.iter().zip(&ext) {
                        (c.set)(&mut x, r[k.expect("checked")]);
                    }
                    row.extras = Some(x);
                }
                if with_tank {
                    let mut x = TankRow::default();
                    for (c, k) in TANK_COLUMNS.iter().zip(&tnk) {
                        (c.set)(&mut x, r[k.expect("checked")]);
                    }
                    row.tank = Some(x);
                }
                if with_held {
                    let mut x = HeldRow::default();
                    for (c, k) in HELD_COLUMNS.iter().zip(&hld) {
                        (c.set)(&mut x, r[k.expect("checked")]);
                    }
                    row.held = Some(x);
                }
                if with_les {
                    let mut x = LesRow::default();
                    for (c, k) in LES_COLUMNS.iter().zip(&les) {
                        (c.set)(&mut x, r[k.expect("checked")]);
                    }
                    row.les = Some(x);
                }
                if with_faces {
                    let mut x = FacesRow::default();
                    for (c, k) in FACES_COLUMNS.iter().zip(&fcs) {
                        (c.set)(&mut x, r[k.expect("checked")]);
                    }
                    row.faces = Some(x);
                }
                if with_dec {
                    let mut d = DecompositionRow::default();
                    for (c, k) in DECOMPOSITION_COLUMNS.iter().zip(&dec) {
                        (c.set)(&mut d, k.map_or(f64::NAN, |k| r[k]));
                    }
                    row.decomposition = Some(d);
                }
                row
            })
            .collect())
    }
}
