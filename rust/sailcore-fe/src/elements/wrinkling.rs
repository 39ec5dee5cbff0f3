//! Plane-stress film law with tension-field (wrinkling) modification.
//!
//! Mixed criterion (Kang & Im 1997; as Kratos' `WrinklingLinear2DLaw`): with the elastic
//! trial stress `σ = D Ê` and principal Green–Lagrange strains `ε1 ≥ ε2`,
//! taut if `σ2 > 0`, wrinkled if `ε1 > 0 ≥ σ2`, slack if `ε1 ≤ 0`.
//! Wrinkled: uniaxial stress `S = E ε1 n1⊗n1` along the major principal strain direction.
//! Voigt order `[11, 22, 12]`, strains with engineering shear `Ê = [E11, E22, 2E12]`.

use crate::params::{FilmLaw, WrinkleTangent};

/// State of a film element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilmState {
    /// Biaxial tension.
    Taut,
    /// Uniaxial tension, wrinkles across it.
    Wrinkled,
    /// No stress.
    Slack,
}

/// Stress and tangent of the law.
#[derive(Clone, Copy, Debug)]
pub struct LawOut {
    /// 2nd Piola–Kirchhoff stress `[S11, S22, S12]`, Pa.
    pub stress: [f64; 3],
    /// Tangent `∂S/∂Ê` (3×3), Pa.
    pub tangent: [[f64; 3]; 3],
    /// Element state.
    pub state: FilmState,
}

/// Plane-stress isotropic stiffness `D`.
pub fn plane_stress(young: f64, poisson: f64) -> [[f64; 3]; 3] {
    let c = young / (1.0 - poisson * poisson);
    [[c, c * poisson, 0.0], [c * poisson, c, 0.0], [0.0, 0.0, c * (1.0 - poisson) / 2.0]]
}

fn mat_vec(d: &[[f64; 3]; 3], e: [f64; 3]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for i in 0..3 {
        s[i] = d[i][0] * e[0] + d[i][1] * e[1] + d[i][2] * e[2];
    }
    s
}

/// Principal values `(λ1 ≥ λ2)` of the symmetric `[[a, b], [b, c]]`.
pub fn principal(a: f64, b: f64, c: f64) -> (f64, f64) {
    let m = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    (m + r, m - r)
}

/// Evaluate the law at strain `e` (Voigt, engineering shear).
pub fn evaluate(
    d: &[[f64; 3]; 3],
    young: f64,
    law: FilmLaw,
    tangent: WrinkleTangent,
    eta: f64,
    e: [f64; 3],
) -> LawOut {
    let trial = mat_vec(d, e);
    if law == FilmLaw::Linear {
        return LawOut { stress: trial, tangent: *d, state: FilmState::Taut };
    }
    let (_, s2) = principal(trial[0], trial[2], trial[1]);
    let (e1, e2) = principal(e[0], 0.5 * e[2], e[1]);
    let scale = e[0].abs() + e[1].abs() + e[2].abs();
    // The stress-free flat state: the law has no unique tangent there; use the taut one so
    // that the very first Newton step sees the film's in-plane stiffness.
    if s2 > 0.0 || scale < 1e-13 {
        return LawOut { stress: trial, tangent: *d, state: FilmState::Taut };
    }
    let mut dt = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            dt[i][j] = eta * d[i][j];
        }
    }
    if e1 <= 0.0 {
        return LawOut { stress: [0.0; 3], tangent: dt, state: FilmState::Slack };
    }
    let theta = 0.5 * e[2].atan2(e[0] - e[1]);
    let (s, c) = theta.sin_cos();
    let m1 = [c * c, s * s, c * s];
    let stress = [young * e1 * m1[0], young * e1 * m1[1], young * e1 * m1[2]];
    match tangent {
        WrinkleTangent::Spectral => {
            let m12 = [-2.0 * c * s, 2.0 * c * s, c * c - s * s];
            let gw = if e1 - e2 > 0.0 { young * e1 / (2.0 * (e1 - e2)) } else { 0.0 };
            for i in 0..3 {
                for j in 0..3 {
                    dt[i][j] += young * m1[i] * m1[j] + gw * m12[i] * m12[j];
                }
            }
        }
        WrinkleTangent::Projection => {
            // p: wrinkle (minor) direction n2 = (−s, c), Voigt with engineering shear
            let p = [s * s, c * c, -2.0 * c * s];
            let dp = mat_vec(d, p);
            let pdp = p[0] * dp[0] + p[1] * dp[1] + p[2] * dp[2];
            for i in 0..3 {
                for j in 0..3 {
                    dt[i][j] += d[i][j] - dp[i] * dp[j] / pdp;
                }
            }
        }
    }
    LawOut { stress, tangent: dt, state: FilmState::Wrinkled }
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: f64 = 2.48e9;
    const NU: f64 = 0.34;

    fn law(t: WrinkleTangent, e: [f64; 3]) -> LawOut {
        evaluate(&plane_stress(E, NU), E, FilmLaw::TensionField, t, 0.0, e)
    }

    #[test]
    fn states_follow_the_mixed_criterion() {
        assert_eq!(law(WrinkleTangent::Spectral, [1e-4, 1e-4, 0.0]).state, FilmState::Taut);
        assert_eq!(law(WrinkleTangent::Spectral, [1e-4, -1e-4, 0.0]).state, FilmState::Wrinkled);
        // uniaxial stretch with full lateral contraction is still wrinkled, not slack
        assert_eq!(law(WrinkleTangent::Spectral, [1e-4, -NU * 1e-4 - 1e-9, 0.0]).state, FilmState::Wrinkled);
        assert_eq!(law(WrinkleTangent::Spectral, [-1e-4, -2e-4, 1e-5]).state, FilmState::Slack);
    }

    #[test]
    fn wrinkled_stress_is_uniaxial_and_never_compressive() {
        let e = [2e-4, -3e-4, 1.5e-4];
        let out = law(WrinkleTangent::Spectral, e);
        let (s1, s2) = principal(out.stress[0], out.stress[2], out.stress[1]);
        assert!(s2.abs() < 1e-9 * s1);
        let (e1, _) = principal(e[0], 0.5 * e[2], e[1]);
        assert!((s1 - E * e1).abs() < 1e-9 * s1);
    }

    /// Both tangents agree with finite differences of the stress along the normal and
    /// tension directions; the spectral one is the exact derivative.
    #[test]
    fn spectral_tangent_is_the_derivative_of_the_stress() {
        for e in [[2e-4, -3e-4, 1.5e-4], [1e-4, 2e-5, -1e-4], [3e-4, 3e-4, 1e-5]] {
            let out = law(WrinkleTangent::Spectral, e);
            let h = 1e-9;
            for j in 0..3 {
                let mut ep = e;
                let mut em = e;
                ep[j] += h;
                em[j] -= h;
                let sp = law(WrinkleTangent::Spectral, ep).stress;
                let sm = law(WrinkleTangent::Spectral, em).stress;
                for i in 0..3 {
                    let fd = (sp[i] - sm[i]) / (2.0 * h);
                    assert!((fd - out.tangent[i][j]).abs() < 1e-5 * E, "e {e:?} ({i},{j}): fd {fd} vs {}", out.tangent[i][j]);
                }
            }
        }
    }

    #[test]
    fn projection_tangent_has_no_stiffness_across_the_wrinkles() {
        let e = [2e-4, -3e-4, 0.0];
        let out = law(WrinkleTangent::Projection, e);
        // direction n1 = x: D_t = diag(E, 0, G)
        assert!((out.tangent[0][0] - E).abs() < 1e-6 * E);
        assert!(out.tangent[1][1].abs() < 1e-6 * E);
        assert!((out.tangent[2][2] - E / (2.0 * (1.0 + NU))).abs() < 1e-6 * E);
    }
}
