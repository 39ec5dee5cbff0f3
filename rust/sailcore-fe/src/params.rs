//! Parameters of the five-point connected square sail (Li, Ma & Wang 2011, Sec. III, Table 1).
//!
//! Every dimension, material, prestress, point mass and mesh density is a field; the
//! defaults are the paper's values.  Open geometric choices the paper does not fix are
//! enums ([`CornerPlacement`], [`FilmTiling`]) documented in `docs/structure.md`.

use crate::error::{invalid, Result};

/// Linear elastic isotropic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Young's modulus E, Pa.
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
}

/// Where the membrane corners sit, `cable length` away from the attachment point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CornerPlacement {
    /// On the bisector of the hub–tip–tip triangle's angle at that attachment point
    /// (the film triangle keeps the outline of the boom triangle).
    Bisector,
    /// Along the line from the attachment point to the boom triangle's centroid.
    Centroid,
}

/// How the film triangle of a quadrant is tiled with 3-node triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilmTiling {
    /// Three kites (corner, two edge midpoints, centroid), each a `d × d` grid of
    /// quadrilaterals cut along the shorter diagonal: `6 d²` triangles (d = 12 → 864).
    Kites,
    /// Uniform barycentric subdivision into `d²` similar triangles.
    Uniform,
}

/// Membrane constitutive law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilmLaw {
    /// Tension-field (wrinkling) law with the mixed taut/wrinkled/slack test.
    TensionField,
    /// Plain linear St. Venant–Kirchhoff film that carries compression (for comparison).
    Linear,
}

/// Tangent of the wrinkled state (both give the same stress).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrinkleTangent {
    /// Consistent spectral tangent, shear modulus `G_w = E ε1 / (2(ε1 − ε2))`.
    Spectral,
    /// Fixed-direction projection `D − D p pᵀ D / (pᵀ D p)` (keeps the full shear G).
    Projection,
}

/// All parameters of the sail model.
#[derive(Clone, Debug, PartialEq)]
pub struct SailParams {
    /// Boom length, m (106).
    pub boom_length: f64,
    /// Boom pipe outer radius, m (0.229).
    pub boom_radius: f64,
    /// Boom wall thickness, m (7.5e-6).
    pub boom_thickness: f64,
    /// Boom material (1908 kg/m³, 124 GPa, 0.30).
    pub boom_material: Material,
    /// Beam elements per boom (24).
    pub boom_elements: usize,
    /// Film thickness, m (2.5e-6).
    pub film_thickness: f64,
    /// Film material (1572 kg/m³, 2.48 GPa, 0.34).
    pub film_material: Material,
    /// Mesh density of one quadrant's film (12: 864 triangles with [`FilmTiling::Kites`]).
    pub film_divisions: usize,
    /// Tiling of a quadrant.
    pub film_tiling: FilmTiling,
    /// Membrane law.
    pub film_law: FilmLaw,
    /// Tangent of wrinkled elements.
    pub wrinkle_tangent: WrinkleTangent,
    /// Residual stiffness factor η added to the tangent of wrinkled and slack film (1e-6).
    pub residual_stiffness: f64,
    /// Cable radius, m (0.5e-3).
    pub cable_radius: f64,
    /// Cable material (1440 kg/m³, 62 GPa, 0.36).
    pub cable_material: Material,
    /// Hub cable length, m (0.42).
    pub hub_cable_length: f64,
    /// Tip cable length, m (0.67).
    pub tip_cable_length: f64,
    /// Initial stress of the four hub cables, Pa (0.19e9).
    pub hub_cable_stress: f64,
    /// Initial stress of the eight tip cables, Pa (0.12e9).
    pub tip_cable_stress: f64,
    /// Where the membrane corners sit.
    pub corner_placement: CornerPlacement,
    /// Mast length along +z, m (2).
    pub mast_length: f64,
    /// Mast pipe outer radius, m (0.01705).
    pub mast_radius: f64,
    /// Mast wall thickness, m (0.005).
    pub mast_thickness: f64,
    /// Mast material (7660 kg/m³, 124 GPa, 0.30).
    pub mast_material: Material,
    /// Beam elements of the mast (1).
    pub mast_elements: usize,
    /// Tip plate mass at each boom end, kg (0.58).
    pub tip_mass: f64,
    /// Payload mass at the mast end, kg (228).
    pub payload_mass: f64,
    /// Stowage mass at the hub, kg (54.84).
    pub hub_mass: f64,
}

impl Default for SailParams {
    fn default() -> Self {
        SailParams {
            boom_length: 106.0,
            boom_radius: 0.229,
            boom_thickness: 7.5e-6,
            boom_material: Material { density: 1908.0, young: 124e9, poisson: 0.30 },
            boom_elements: 24,
            film_thickness: 2.5e-6,
            film_material: Material { density: 1572.0, young: 2.48e9, poisson: 0.34 },
            film_divisions: 12,
            film_tiling: FilmTiling::Kites,
            film_law: FilmLaw::TensionField,
            wrinkle_tangent: WrinkleTangent::Spectral,
            residual_stiffness: 1e-6,
            cable_radius: 0.5e-3,
            cable_material: Material { density: 1440.0, young: 62e9, poisson: 0.36 },
            hub_cable_length: 0.42,
            tip_cable_length: 0.67,
            hub_cable_stress: 0.19e9,
            tip_cable_stress: 0.12e9,
            corner_placement: CornerPlacement::Centroid,
            mast_length: 2.0,
            mast_radius: 0.01705,
            mast_thickness: 0.005,
            mast_material: Material { density: 7660.0, young: 124e9, poisson: 0.30 },
            mast_elements: 1,
            tip_mass: 0.58,
            payload_mass: 228.0,
            hub_mass: 54.84,
        }
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, "a finite value > 0", v))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, "a finite value >= 0", v))
    }
}

fn material(prefix: &str, m: &Material) -> Result<()> {
    positive(&format!("{prefix}_density"), m.density)?;
    positive(&format!("{prefix}_young"), m.young)?;
    if !(m.poisson > -1.0 && m.poisson < 0.5) {
        return Err(invalid(&format!("{prefix}_poisson"), "a value in (-1, 0.5)", m.poisson));
    }
    Ok(())
}

impl SailParams {
    /// Check every field; the error names the field.
    pub fn validate(&self) -> Result<()> {
        positive("boom_length", self.boom_length)?;
        positive("boom_radius", self.boom_radius)?;
        positive("boom_thickness", self.boom_thickness)?;
        if self.boom_thickness > self.boom_radius {
            return Err(invalid("boom_thickness", "<= boom_radius", self.boom_thickness));
        }
        material("boom", &self.boom_material)?;
        if self.boom_elements < 1 {
            return Err(invalid("boom_elements", "at least 1", self.boom_elements));
        }
        positive("film_thickness", self.film_thickness)?;
        material("film", &self.film_material)?;
        if self.film_divisions < 1 {
            return Err(invalid("film_divisions", "at least 1", self.film_divisions));
        }
        non_negative("residual_stiffness", self.residual_stiffness)?;
        positive("cable_radius", self.cable_radius)?;
        material("cable", &self.cable_material)?;
        positive("hub_cable_length", self.hub_cable_length)?;
        positive("tip_cable_length", self.tip_cable_length)?;
        non_negative("hub_cable_stress", self.hub_cable_stress)?;
        non_negative("tip_cable_stress", self.tip_cable_stress)?;
        if self.hub_cable_length + self.tip_cable_length >= 0.5 * self.boom_length {
            return Err(invalid("tip_cable_length", "cables much shorter than the booms", self.tip_cable_length));
        }
        positive("mast_length", self.mast_length)?;
        positive("mast_radius", self.mast_radius)?;
        positive("mast_thickness", self.mast_thickness)?;
        if self.mast_thickness > self.mast_radius {
            return Err(invalid("mast_thickness", "<= mast_radius", self.mast_thickness));
        }
        material("mast", &self.mast_material)?;
        if self.mast_elements < 1 {
            return Err(invalid("mast_elements", "at least 1", self.mast_elements));
        }
        non_negative("tip_mass", self.tip_mass)?;
        non_negative("payload_mass", self.payload_mass)?;
        non_negative("hub_mass", self.hub_mass)?;
        Ok(())
    }
}
