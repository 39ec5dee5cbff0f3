//! Parameters of the five-point connected square sail (Li, Ma & Wang 2011, Sec. III, Table 1).
//!
//! Every dimension, material, prestress, point mass and mesh density is a field; the
//! defaults are the paper's values.  Open geometric choices the paper does not fix are
//! enums ([`CornerPlacement`], [`FilmTiling`]) documented in `docs/structure.md`.
//!
//! [`SailParams::names`], [`SailParams::get`] and [`SailParams::set`] give every parameter
//! by one flat name (materials as `<part>_density|young|poisson`), from one table, so that a
//! binding or a file format need not list the fields again.

use std::fmt;

use crate::error::{invalid, FeError, Result};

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

/// The value of one named sail parameter (see [`SailParams::names`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamValue {
    /// A real number in SI units (m, Pa, kg/m³, kg; Poisson's ratio and η dimensionless).
    Float(f64),
    /// A count (elements per beam, mesh divisions).
    Count(usize),
    /// One of the names [`SailParams::choices`] lists for the parameter.
    Choice(&'static str),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Float(v) => write!(f, "the number {v}"),
            ParamValue::Count(n) => write!(f, "the count {n}"),
            ParamValue::Choice(s) => write!(f, "the name {s:?}"),
        }
    }
}

/// A choice parameter's enum: its names, in the order of its values.
trait Named: Copy + PartialEq + 'static {
    const NAMES: &'static [&'static str];
    const VALUES: &'static [Self];

    fn name(self) -> &'static str {
        Self::NAMES[Self::VALUES.iter().position(|v| *v == self).expect("every value is named")]
    }

    fn from_name(name: &str) -> Option<Self> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::VALUES[i])
    }
}

impl Named for CornerPlacement {
    const NAMES: &'static [&'static str] = &["centroid", "bisector"];
    const VALUES: &'static [Self] = &[CornerPlacement::Centroid, CornerPlacement::Bisector];
}

impl Named for FilmTiling {
    const NAMES: &'static [&'static str] = &["kites", "uniform"];
    const VALUES: &'static [Self] = &[FilmTiling::Kites, FilmTiling::Uniform];
}

impl Named for FilmLaw {
    const NAMES: &'static [&'static str] = &["tension_field", "linear"];
    const VALUES: &'static [Self] = &[FilmLaw::TensionField, FilmLaw::Linear];
}

impl Named for WrinkleTangent {
    const NAMES: &'static [&'static str] = &["spectral", "projection"];
    const VALUES: &'static [Self] = &[WrinkleTangent::Spectral, WrinkleTangent::Projection];
}

/// How one named parameter is read and written.
enum Access {
    Float(fn(&SailParams) -> f64, fn(&mut SailParams) -> &mut f64),
    Count(fn(&SailParams) -> usize, fn(&mut SailParams) -> &mut usize),
    /// Names, getter, setter (false: not one of the names).
    Choice(&'static [&'static str], fn(&SailParams) -> &'static str, fn(&mut SailParams, &str) -> bool),
}

struct Param {
    name: &'static str,
    access: Access,
}

macro_rules! float {
    ($name:literal, $($field:ident).+) => {
        Param { name: $name, access: Access::Float(|p| p.$($field).+, |p| &mut p.$($field).+) }
    };
}

macro_rules! count {
    ($name:literal, $field:ident) => {
        Param { name: $name, access: Access::Count(|p| p.$field, |p| &mut p.$field) }
    };
}

macro_rules! choice {
    ($name:literal, $field:ident, $ty:ty) => {
        Param {
            name: $name,
            access: Access::Choice(
                <$ty as Named>::NAMES,
                |p| p.$field.name(),
                |p, s| match <$ty as Named>::from_name(s) {
                    Some(v) => {
                        p.$field = v;
                        true
                    }
                    None => false,
                },
            ),
        }
    };
}

const N_PARAMS: usize = 35;

/// The one table of the parameters, in the order of [`SailParams::names`].
const PARAMS: [Param; N_PARAMS] = [
    float!("boom_length", boom_length),
    float!("boom_radius", boom_radius),
    float!("boom_thickness", boom_thickness),
    float!("boom_density", boom_material.density),
    float!("boom_young", boom_material.young),
    float!("boom_poisson", boom_material.poisson),
    count!("boom_elements", boom_elements),
    float!("film_thickness", film_thickness),
    float!("film_density", film_material.density),
    float!("film_young", film_material.young),
    float!("film_poisson", film_material.poisson),
    count!("film_divisions", film_divisions),
    choice!("film_tiling", film_tiling, FilmTiling),
    choice!("film_law", film_law, FilmLaw),
    choice!("wrinkle_tangent", wrinkle_tangent, WrinkleTangent),
    float!("residual_stiffness", residual_stiffness),
    float!("cable_radius", cable_radius),
    float!("cable_density", cable_material.density),
    float!("cable_young", cable_material.young),
    float!("cable_poisson", cable_material.poisson),
    float!("hub_cable_length", hub_cable_length),
    float!("tip_cable_length", tip_cable_length),
    float!("hub_cable_stress", hub_cable_stress),
    float!("tip_cable_stress", tip_cable_stress),
    choice!("corner_placement", corner_placement, CornerPlacement),
    float!("mast_length", mast_length),
    float!("mast_radius", mast_radius),
    float!("mast_thickness", mast_thickness),
    float!("mast_density", mast_material.density),
    float!("mast_young", mast_material.young),
    float!("mast_poisson", mast_material.poisson),
    count!("mast_elements", mast_elements),
    float!("tip_mass", tip_mass),
    float!("payload_mass", payload_mass),
    float!("hub_mass", hub_mass),
];

static NAMES: [&str; N_PARAMS] = {
    let mut names = [""; N_PARAMS];
    let mut i = 0;
    while i < N_PARAMS {
        names[i] = PARAMS[i].name;
        i += 1;
    }
    names
};

fn param(name: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.name == name)
}

/// Levenshtein distance (for the suggestion of an unknown name).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != cb)).min(row[j] + 1).min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

fn unknown(name: &str) -> FeError {
    let close = NAMES.iter().map(|n| (edit_distance(name, n), *n)).min().filter(|(d, _)| *d <= 2);
    let hint = close.map(|(_, n)| format!(" (did you mean `{n}`?)")).unwrap_or_default();
    invalid(name, "the name of a sail parameter", format!("unknown sail parameter {name:?}{hint}"))
}

impl SailParams {
    /// Every parameter name, in a stable order: the fields in declaration order, each
    /// material spelled as three names right after its part's geometry
    /// (`boom_length, boom_radius, boom_thickness, boom_density, boom_young, boom_poisson,
    /// boom_elements, film_thickness, film_density, film_young, film_poisson, …,
    /// cable_radius, cable_density, cable_young, cable_poisson, …, mast_density, mast_young,
    /// mast_poisson, mast_elements, tip_mass, payload_mass, hub_mass`).
    pub fn names() -> &'static [&'static str] {
        &NAMES
    }

    /// The value of parameter `name` (`None` for an unknown name).
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        Some(match param(name)?.access {
            Access::Float(get, _) => ParamValue::Float(get(self)),
            Access::Count(get, _) => ParamValue::Count(get(self)),
            Access::Choice(_, get, _) => ParamValue::Choice(get(self)),
        })
    }

    /// Set one parameter.  The value's kind must be the parameter's ([`ParamValue::Float`],
    /// [`ParamValue::Count`], or [`ParamValue::Choice`] among [`SailParams::choices`]), else
    /// [`FeError::InvalidParameter`] naming the field, what was expected and what was got;
    /// an unknown name is an `InvalidParameter` too.  Ranges are not checked here (they can
    /// depend on other fields): [`SailParams::validate`] checks them, and every analysis
    /// calls it.
    pub fn set(&mut self, name: &str, value: ParamValue) -> Result<()> {
        let p = param(name).ok_or_else(|| unknown(name))?;
        match (&p.access, value) {
            (Access::Float(_, field), ParamValue::Float(v)) => *field(self) = v,
            (Access::Float(..), v) => return Err(invalid(name, "a real number", v)),
            (Access::Count(_, field), ParamValue::Count(n)) => *field(self) = n,
            (Access::Count(..), v) => return Err(invalid(name, "a non-negative integer", v)),
            (Access::Choice(names, _, set), v) => {
                let ok = matches!(v, ParamValue::Choice(s) if set(self, s));
                if !ok {
                    let options: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
                    return Err(invalid(name, format!("one of {}", options.join(", ")), v));
                }
            }
        }
        Ok(())
    }

    /// The allowed names of a choice parameter (`corner_placement`: centroid, bisector;
    /// `film_tiling`: kites, uniform; `film_law`: tension_field, linear; `wrinkle_tangent`:
    /// spectral, projection; the first is the default), `None` for the others.
    pub fn choices(name: &str) -> Option<&'static [&'static str]> {
        match param(name)?.access {
            Access::Choice(names, _, _) => Some(names),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names the Python binding has always used (`sailcore.structure` keywords).
    const BINDING_NAMES: [&str; 35] = [
        "boom_length", "boom_radius", "boom_thickness", "boom_elements", "film_thickness", "film_divisions",
        "film_tiling", "film_law", "wrinkle_tangent", "residual_stiffness", "cable_radius", "hub_cable_length",
        "tip_cable_length", "hub_cable_stress", "tip_cable_stress", "corner_placement", "mast_length", "mast_radius",
        "mast_thickness", "mast_elements", "tip_mass", "payload_mass", "hub_mass", "boom_density", "boom_young",
        "boom_poisson", "film_density", "film_young", "film_poisson", "cable_density", "cable_young", "cable_poisson",
        "mast_density", "mast_young", "mast_poisson",
    ];

    /// A value of the same kind that differs from `v`.
    fn other(name: &str, v: ParamValue) -> ParamValue {
        match v {
            ParamValue::Float(x) => ParamValue::Float(1.5 * x + 1.0),
            ParamValue::Count(n) => ParamValue::Count(n + 1),
            ParamValue::Choice(s) => ParamValue::Choice(SailParams::choices(name).unwrap().iter().find(|c| **c != s).unwrap()),
        }
    }

    #[test]
    fn names_are_the_bindings_and_unique() {
        let mut got: Vec<&str> = SailParams::names().to_vec();
        let mut want = BINDING_NAMES.to_vec();
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want);
        got.dedup();
        assert_eq!(got.len(), N_PARAMS);
    }

    #[test]
    fn defaults_through_the_table() {
        let p = SailParams::default();
        let f = |n: &str| match p.get(n) {
            Some(ParamValue::Float(v)) => v,
            other => panic!("{n}: {other:?}"),
        };
        assert_eq!(f("boom_length"), 106.0);
        assert_eq!(f("boom_young"), 124e9);
        assert_eq!(f("film_poisson"), 0.34);
        assert_eq!(f("cable_density"), 1440.0);
        assert_eq!(f("mast_density"), 7660.0);
        assert_eq!(f("hub_mass"), 54.84);
        assert_eq!(p.get("boom_elements"), Some(ParamValue::Count(24)));
        assert_eq!(p.get("film_divisions"), Some(ParamValue::Count(12)));
        assert_eq!(p.get("mast_elements"), Some(ParamValue::Count(1)));
        assert_eq!(p.get("corner_placement"), Some(ParamValue::Choice("centroid")));
        assert_eq!(p.get("film_tiling"), Some(ParamValue::Choice("kites")));
        assert_eq!(p.get("film_law"), Some(ParamValue::Choice("tension_field")));
        assert_eq!(p.get("wrinkle_tangent"), Some(ParamValue::Choice("spectral")));
        assert_eq!(p.get("nonsense"), None);
        for n in SailParams::names() {
            let is_choice = matches!(p.get(n), Some(ParamValue::Choice(_)));
            assert_eq!(SailParams::choices(n).is_some(), is_choice, "{n}");
        }
    }

    /// get() of every name round-trips through set(); each name writes its own field (a
    /// changed value changes that name only), and changing every name changes every field.
    #[test]
    fn get_set_round_trip_and_every_field_is_reached() {
        let base = SailParams::default();
        let mut copy = SailParams { boom_length: 1.0, film_divisions: 3, film_law: FilmLaw::Linear, ..base.clone() };
        for n in SailParams::names() {
            copy.set(n, base.get(n).unwrap()).unwrap();
        }
        assert_eq!(copy, base);

        let mut all = base.clone();
        for n in SailParams::names() {
            let v = other(n, base.get(n).unwrap());
            let mut one = base.clone();
            one.set(n, v).unwrap();
            assert_eq!(one.get(n), Some(v), "{n}");
            for m in SailParams::names().iter().filter(|m| *m != n) {
                assert_eq!(one.get(m), base.get(m), "setting {n} changed {m}");
            }
            all.set(n, v).unwrap();
        }
        let m = |x: &Material| Material { density: 1.5 * x.density + 1.0, young: 1.5 * x.young + 1.0, poisson: 1.5 * x.poisson + 1.0 };
        let f = |x: f64| 1.5 * x + 1.0;
        let b = &base;
        let want = SailParams {
            boom_length: f(b.boom_length),
            boom_radius: f(b.boom_radius),
            boom_thickness: f(b.boom_thickness),
            boom_material: m(&b.boom_material),
            boom_elements: b.boom_elements + 1,
            film_thickness: f(b.film_thickness),
            film_material: m(&b.film_material),
            film_divisions: b.film_divisions + 1,
            film_tiling: FilmTiling::Uniform,
            film_law: FilmLaw::Linear,
            wrinkle_tangent: WrinkleTangent::Projection,
            residual_stiffness: f(b.residual_stiffness),
            cable_radius: f(b.cable_radius),
            cable_material: m(&b.cable_material),
            hub_cable_length: f(b.hub_cable_length),
            tip_cable_length: f(b.tip_cable_length),
            hub_cable_stress: f(b.hub_cable_stress),
            tip_cable_stress: f(b.tip_cable_stress),
            corner_placement: CornerPlacement::Bisector,
            mast_length: f(b.mast_length),
            mast_radius: f(b.mast_radius),
            mast_thickness: f(b.mast_thickness),
            mast_material: m(&b.mast_material),
            mast_elements: b.mast_elements + 1,
            tip_mass: f(b.tip_mass),
            payload_mass: f(b.payload_mass),
            hub_mass: f(b.hub_mass),
        };
        assert_eq!(all, want);
    }

    fn message(e: FeError) -> (String, String) {
        match &e {
            FeError::InvalidParameter { field, .. } => (field.clone(), e.to_string()),
            other => panic!("not InvalidParameter: {other:?}"),
        }
    }

    #[test]
    fn wrong_kinds_and_unknown_names_are_invalid_parameters() {
        let mut p = SailParams::default();
        let (field, m) = message(p.set("boom_elements", ParamValue::Float(24.0)).unwrap_err());
        assert_eq!(field, "boom_elements");
        assert_eq!(m, "invalid parameter `boom_elements`: expected a non-negative integer, got the number 24");
        let (field, m) = message(p.set("boom_length", ParamValue::Choice("long")).unwrap_err());
        assert_eq!(field, "boom_length");
        assert!(m.contains("expected a real number") && m.contains("\"long\""), "{m}");
        let (field, m) = message(p.set("film_law", ParamValue::Choice("elastic")).unwrap_err());
        assert_eq!(field, "film_law");
        assert!(m.contains("one of \"tension_field\", \"linear\"") && m.contains("\"elastic\""), "{m}");
        let (_, m) = message(p.set("corner_placement", ParamValue::Count(1)).unwrap_err());
        assert!(m.contains("one of \"centroid\", \"bisector\"") && m.contains("the count 1"), "{m}");
        assert_eq!(p, SailParams::default(), "a rejected set changes nothing");

        let (field, m) = message(p.set("boom_lenght", ParamValue::Float(1.0)).unwrap_err());
        assert_eq!(field, "boom_lenght");
        assert!(m.contains("unknown sail parameter") && m.contains("did you mean `boom_length`"), "{m}");
        let (_, m) = message(p.set("colour", ParamValue::Float(1.0)).unwrap_err());
        assert!(m.contains("unknown sail parameter \"colour\"") && !m.contains("did you mean"), "{m}");
        assert!(m.len() < 120, "short: {m}");
        assert_eq!(SailParams::choices("boom_length"), None);
        assert_eq!(SailParams::choices("colour"), None);
        assert_eq!(SailParams::choices("wrinkle_tangent"), Some(&["spectral", "projection"][..]));
    }

    /// validate() names the field of an out-of-range value.
    #[test]
    fn validation_names_the_field() {
        for (name, v) in [
            ("boom_length", ParamValue::Float(-1.0)),
            ("film_poisson", ParamValue::Float(0.5)),
            ("cable_young", ParamValue::Float(f64::NAN)),
            ("mast_elements", ParamValue::Count(0)),
            ("hub_mass", ParamValue::Float(-0.1)),
            ("residual_stiffness", ParamValue::Float(f64::INFINITY)),
        ] {
            let mut p = SailParams::default();
            p.set(name, v).unwrap();
            let (field, m) = message(p.validate().unwrap_err());
            assert_eq!(field, name, "{m}");
        }
        SailParams::default().validate().unwrap();
    }
}
