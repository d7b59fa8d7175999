//! Sirono (2004) porous ice: power laws in the filling factor ϕ = ρ/ρ₀ and an equation of
//! state with permanent compaction and dilation through the reference density ρ′₀
//! (docs/model.md §2).

use serde::{Deserialize, Serialize};

use super::{Branch, EosState, Material};
use crate::validate::{non_negative, positive, ScenarioError};

/// Porous agglomerate material. Defaults are the study's values (Schäfer et al. 2007).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SironoPorous {
    /// ρ₀: density of the undisturbed agglomerate [kg/m³].
    #[serde(default = "d_rho0")]
    pub initial_density: f64,
    /// ρ_s: density of the solid matrix (porosity is 1 − ρ/ρ_s) [kg/m³].
    #[serde(default = "d_rhos")]
    pub solid_density: f64,
    /// K₀ in K(ϕ) = K₀ ϕ^γ [Pa].
    #[serde(default = "d_k0")]
    pub bulk_modulus: f64,
    /// γ.
    #[serde(default = "d_gamma")]
    pub bulk_modulus_exponent: f64,
    /// Σ₀ in Σ(ϕ) = Σ₀ ϕ^α [Pa].
    #[serde(default = "d_sigma0")]
    pub compressive_strength: f64,
    /// α.
    #[serde(default = "d_alpha")]
    pub compressive_strength_exponent: f64,
    /// T₀ in T(ϕ) = T₀ ϕ^β [Pa].
    #[serde(default = "d_t0")]
    pub tensile_strength: f64,
    /// β.
    #[serde(default = "d_beta")]
    pub tensile_strength_exponent: f64,
    /// μ / K (the study: ½).
    #[serde(default = "d_mu_ratio")]
    pub shear_modulus_ratio: f64,
    /// ρ′₀ never falls below this fraction of ρ₀ (guards runaway dilation).
    #[serde(default = "d_floor")]
    pub reference_density_floor: f64,
    /// Whether plastic flow moves the reference density ρ′₀ (permanent compaction and
    /// dilation, the model as stated). With `false`, ρ′₀ stays at ρ₀: the caps still limit
    /// the pressure, but a compacted particle springs back to ρ₀ when unloaded
    /// (recoverable compaction: p = clamp(K₀(ρ/ρ₀ − 1), −T(ρ), Σ(ρ)), path independent).
    #[serde(default = "d_history")]
    pub compaction_history: bool,
    /// The shear (von Mises yield) strength law.
    #[serde(default)]
    pub shear_strength_law: ShearStrengthLaw,
}

/// Y(ϕ) from the compressive and tensile strengths (docs/model.md §2 and §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShearStrengthLaw {
    /// Y = √(2 T Σ / 3): the specification's reading of the study.
    #[default]
    TwoThirdsGeometricMean,
    /// Y = √(Σ |T|): the group's later code (miluphcuda), 22 % above the former.
    GeometricMean,
}

fn d_rho0() -> f64 {
    100.0
}
fn d_rhos() -> f64 {
    1000.0
}
fn d_k0() -> f64 {
    6e5
}
fn d_gamma() -> f64 {
    4.0
}
fn d_sigma0() -> f64 {
    600.0
}
fn d_alpha() -> f64 {
    6.0
}
fn d_t0() -> f64 {
    6000.0
}
fn d_beta() -> f64 {
    5.0
}
fn d_mu_ratio() -> f64 {
    0.5
}
fn d_floor() -> f64 {
    1e-3
}
fn d_history() -> bool {
    true
}

impl Default for SironoPorous {
    fn default() -> Self {
        SironoPorous {
            initial_density: d_rho0(),
            solid_density: d_rhos(),
            bulk_modulus: d_k0(),
            bulk_modulus_exponent: d_gamma(),
            compressive_strength: d_sigma0(),
            compressive_strength_exponent: d_alpha(),
            tensile_strength: d_t0(),
            tensile_strength_exponent: d_beta(),
            shear_modulus_ratio: d_mu_ratio(),
            reference_density_floor: d_floor(),
            compaction_history: d_history(),
            shear_strength_law: ShearStrengthLaw::default(),
        }
    }
}

impl SironoPorous {
    pub(crate) fn validate(&self, at: &str) -> Result<(), ScenarioError> {
        positive(&format!("{at}.initial_density"), self.initial_density)?;
        positive(&format!("{at}.solid_density"), self.solid_density)?;
        if self.solid_density < self.initial_density {
            return Err(ScenarioError::new(format!("{at}.solid_density"), "must be at least the initial density"));
        }
        positive(&format!("{at}.bulk_modulus"), self.bulk_modulus)?;
        positive(&format!("{at}.compressive_strength"), self.compressive_strength)?;
        positive(&format!("{at}.tensile_strength"), self.tensile_strength)?;
        positive(&format!("{at}.shear_modulus_ratio"), self.shear_modulus_ratio)?;
        for (name, e) in [
            ("bulk_modulus_exponent", self.bulk_modulus_exponent),
            ("compressive_strength_exponent", self.compressive_strength_exponent),
            ("tensile_strength_exponent", self.tensile_strength_exponent),
        ] {
            non_negative(&format!("{at}.{name}"), e)?;
            if e > 20.0 {
                return Err(ScenarioError::new(format!("{at}.{name}"), "must be at most 20"));
            }
        }
        positive(&format!("{at}.reference_density_floor"), self.reference_density_floor)?;
        if self.reference_density_floor >= 1.0 {
            return Err(ScenarioError::new(format!("{at}.reference_density_floor"), "must be < 1"));
        }
        Ok(())
    }

    /// K(ϕ′) at the reference state ϕ′ = ρ′₀/ρ₀.
    #[inline]
    pub fn bulk_modulus_at(&self, reference_density: f64) -> f64 {
        self.bulk_modulus * power(reference_density / self.initial_density, self.bulk_modulus_exponent)
    }

    /// Σ(ϕ), the compressive strength at density ρ.
    #[inline]
    pub fn compressive_strength_at(&self, density: f64) -> f64 {
        self.compressive_strength * power(density / self.initial_density, self.compressive_strength_exponent)
    }

    /// T(ϕ), the tensile strength at density ρ.
    #[inline]
    pub fn tensile_strength_at(&self, density: f64) -> f64 {
        self.tensile_strength * power(density / self.initial_density, self.tensile_strength_exponent)
    }

    /// dΣ/dρ, whose square root is the sound speed on the compressive plastic branch.
    #[inline]
    pub fn compressive_strength_slope(&self, density: f64) -> f64 {
        let phi = density / self.initial_density;
        self.compressive_strength
            * self.compressive_strength_exponent
            * power(phi, self.compressive_strength_exponent - 1.0)
            / self.initial_density
    }

    /// Elastic pressure on the line through `reference_density`.
    #[inline]
    pub fn elastic_pressure(&self, density: f64, reference_density: f64) -> f64 {
        self.bulk_modulus_at(reference_density) * (density / reference_density - 1.0)
    }

    /// The reference density r with K(r)(ρ/r − 1) = `target` pressure, for r between
    /// `lo` and `hi` where the residual changes sign. The residual is unimodal on the
    /// compaction interval and monotone on the dilation interval, so the bracket holds one
    /// root; safeguarded Newton keeps it inside the bracket.
    fn solve_reference_density(&self, density: f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
        let residual = |r: f64| self.elastic_pressure(density, r) - target;
        let mut f_lo = residual(lo);
        let mut r = 0.5 * (lo + hi);
        for _ in 0..200 {
            let f = residual(r);
            if f == 0.0 {
                return r;
            }
            if (f > 0.0) == (f_lo > 0.0) {
                lo = r;
                f_lo = f;
            } else {
                hi = r;
            }
            // d/dr [K₀ (r/ρ₀)^γ (ρ/r − 1)] = K(r)/r · (γ(ρ/r − 1) − ρ/r)
            let k = self.bulk_modulus_at(r);
            let slope = k / r * (self.bulk_modulus_exponent * (density / r - 1.0) - density / r);
            let newton = r - f / slope;
            let next =
                if slope != 0.0 && newton > lo.min(hi) && newton < lo.max(hi) { newton } else { 0.5 * (lo + hi) };
            if (next - r).abs() <= 1e-15 * r || (hi - lo).abs() <= 1e-15 * r {
                return next;
            }
            r = next;
        }
        r
    }
}

/// x^e. The power laws are evaluated several times per particle and step (and in every
/// Newton iteration on the compaction cap); the study's exponents are small integers, for
/// which repeated multiplication is several times faster than the general `powf` and
/// agrees with it to a few ulp. Other exponents take `powf`.
#[inline]
fn power(x: f64, exponent: f64) -> f64 {
    if exponent.abs() <= 16.0 && exponent == exponent.trunc() {
        x.powi(exponent as i32)
    } else {
        x.powf(exponent)
    }
}

impl SironoPorous {
    /// The equation of state with ρ′₀ held at ρ₀ (`compaction_history = false`).
    fn recoverable_state(&self, density: f64, cap: f64, tension: f64) -> EosState {
        let rho0 = self.initial_density;
        let trial = self.elastic_pressure(density, rho0);
        let elastic_speed = (self.bulk_modulus / rho0).sqrt();
        let (pressure, sound_speed, branch) = if trial > cap {
            (cap, self.compressive_strength_slope(density).sqrt(), Branch::Compaction)
        } else if trial < -tension {
            (-tension, elastic_speed, Branch::Tension)
        } else {
            (trial, elastic_speed, Branch::Elastic)
        };
        EosState { pressure, sound_speed, reference_density: rho0, branch }
    }
}

impl Material for SironoPorous {
    fn initial_density(&self) -> f64 {
        self.initial_density
    }

    fn equation_of_state(&self, density: f64, reference_density: f64) -> EosState {
        let floor = self.reference_density_floor * self.initial_density;
        let reference_density = reference_density.max(floor);
        let cap = self.compressive_strength_at(density);
        let tension = self.tensile_strength_at(density);
        if !self.compaction_history {
            return self.recoverable_state(density, cap, tension);
        }
        let trial = self.elastic_pressure(density, reference_density);
        if trial > cap {
            // Beyond the critical density ρ_c: flow plastically along Σ(ρ) and move ρ′₀ up
            // so that the elastic line passes through the current state.
            let r = self.solve_reference_density(density, cap, reference_density, density);
            EosState {
                pressure: cap,
                sound_speed: self.compressive_strength_slope(density).sqrt(),
                reference_density: r.max(floor),
                branch: Branch::Compaction,
            }
        } else if trial < -tension {
            // Tensile yield: p = −T(ρ), ρ′₀ moves down towards ρ (permanent dilation).
            let r = self.solve_reference_density(density, -tension, density, reference_density).max(floor);
            EosState {
                pressure: -tension,
                sound_speed: (self.bulk_modulus_at(r) / r).sqrt(),
                reference_density: r,
                branch: Branch::Tension,
            }
        } else {
            EosState {
                pressure: trial,
                sound_speed: (self.bulk_modulus_at(reference_density) / reference_density).sqrt(),
                reference_density,
                branch: Branch::Elastic,
            }
        }
    }

    /// On the compaction cap p = Σ(ρ) and c = √(dΣ/dρ) whatever ρ′₀ becomes, so the
    /// implicit solve for ρ′₀ (the costly part) is skipped there.
    fn pressure_and_sound_speed(&self, density: f64, reference_density: f64) -> (f64, f64) {
        let floor = self.reference_density_floor * self.initial_density;
        if self.compaction_history {
            let cap = self.compressive_strength_at(density);
            if self.elastic_pressure(density, reference_density.max(floor)) > cap {
                return (cap, self.compressive_strength_slope(density).sqrt());
            }
        }
        let e = self.equation_of_state(density, reference_density);
        (e.pressure, e.sound_speed)
    }

    fn bulk_modulus(&self, reference_density: f64) -> f64 {
        self.bulk_modulus_at(reference_density)
    }

    fn shear_modulus(&self, reference_density: f64) -> f64 {
        self.shear_modulus_ratio * self.bulk_modulus_at(reference_density)
    }

    /// Y(ϕ) by [`ShearStrengthLaw`]; the default √(2 T(ϕ) Σ(ϕ) / 3) is the spec's reading
    /// of the study's (ambiguous) formula.
    fn yield_strength(&self, density: f64) -> f64 {
        let product = self.tensile_strength_at(density) * self.compressive_strength_at(density);
        match self.shear_strength_law {
            ShearStrengthLaw::TwoThirdsGeometricMean => (2.0 * product / 3.0).sqrt(),
            ShearStrengthLaw::GeometricMean => product.abs().sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study() -> SironoPorous {
        SironoPorous::default()
    }

    /// The shortcut for predictions gives the equation of state's pressure and sound
    /// speed bit for bit, on every branch.
    #[test]
    fn pressure_and_sound_speed_match_the_equation_of_state() {
        let m = study();
        let rho0 = m.initial_density;
        for reference in [0.8, 1.0, 1.3] {
            for phi in [0.5, 0.9, 0.99, 1.0, 1.001, 1.05, 1.3, 2.0, 3.5] {
                let (rho, r) = (phi * rho0, reference * rho0);
                let e = m.equation_of_state(rho, r);
                let (p, c) = m.pressure_and_sound_speed(rho, r);
                assert_eq!(
                    (p.to_bits(), c.to_bits()),
                    (e.pressure.to_bits(), e.sound_speed.to_bits()),
                    "ϕ {phi}, ϕ′ {reference}"
                );
            }
        }
    }

    /// Loading beyond the critical density follows Σ(ρ) exactly, and the new reference
    /// density puts the elastic line through the state (implicit equation solved to 1e-12).
    #[test]
    fn loading_past_the_cap_follows_sigma() {
        let m = study();
        let rho0 = m.initial_density;
        for phi in [1.01, 1.1, 1.5, 2.0, 3.0] {
            let rho = phi * rho0;
            let e = m.equation_of_state(rho, rho0);
            assert_eq!(e.branch, Branch::Compaction, "ϕ = {phi}");
            assert!((e.pressure - m.compressive_strength_at(rho)).abs() <= 1e-12 * e.pressure);
            let line = m.elastic_pressure(rho, e.reference_density);
            assert!((line - e.pressure).abs() <= 1e-9 * e.pressure, "ϕ = {phi}: {line} vs {}", e.pressure);
            assert!(e.reference_density > rho0 && e.reference_density < rho);
        }
    }

    /// Small compressions stay elastic: p = K₀(ρ/ρ₀ − 1) while below Σ₀ (the critical
    /// filling factor for the study's values is ϕ_c ≈ 1.001).
    #[test]
    fn small_compression_is_elastic() {
        let m = study();
        let rho = 100.05;
        let e = m.equation_of_state(rho, 100.0);
        assert_eq!(e.branch, Branch::Elastic);
        assert!((e.pressure - 6e5 * 0.0005).abs() < 1e-9);
        assert!((e.sound_speed - (6e5f64 / 100.0).sqrt()).abs() < 1e-12);
    }

    /// A load–unload loop: compaction to ϕ = 2, unloading on the new line with K(ρ′₀), tension
    /// capped at −T(ρ), and a permanent ρ′₀ left behind.
    #[test]
    fn load_unload_loop_leaves_permanent_compaction() {
        let m = study();
        let loaded = m.equation_of_state(200.0, 100.0);
        let r = loaded.reference_density;
        // Unload a little: elastic on the new line with the stiffer K(ρ′₀).
        let rho = 0.5 * (r + 200.0);
        let e = m.equation_of_state(rho, r);
        assert_eq!(e.branch, Branch::Elastic);
        let k = m.bulk_modulus * (r / 100.0).powi(4);
        assert!((e.pressure - k * (rho / r - 1.0)).abs() <= 1e-9 * k);
        assert!((e.sound_speed - (k / r).sqrt()).abs() < 1e-9);
        assert_eq!(e.reference_density, r);
        // Fully unloaded at ρ = ρ′₀: stress free, and ρ′₀ > ρ₀ stays (permanent compaction).
        let free = m.equation_of_state(r, r);
        assert!(free.pressure.abs() < 1e-9 && free.reference_density > 150.0);
        // Pulled further: the tension cap −T(ρ) holds and ρ′₀ moves down (dilation).
        let pulled = m.equation_of_state(0.9 * r, r);
        assert_eq!(pulled.branch, Branch::Tension);
        assert!((pulled.pressure + m.tensile_strength_at(0.9 * r)).abs() <= 1e-12 * pulled.pressure.abs());
        assert!(pulled.reference_density < r && pulled.reference_density > 0.9 * r);
        let line = m.elastic_pressure(0.9 * r, pulled.reference_density);
        assert!((line - pulled.pressure).abs() <= 1e-9 * pulled.pressure.abs());
    }

    /// The sound speed switches to √(dΣ/dρ) on the compressive branch.
    #[test]
    fn plastic_sound_speed() {
        let m = study();
        let e = m.equation_of_state(150.0, 100.0);
        let expected = (600.0 * 6.0 * 1.5f64.powi(5) / 100.0).sqrt();
        assert!((e.sound_speed - expected).abs() < 1e-12);
    }

    /// Degenerate inputs never give NaN: tension stronger than the bulk modulus, tiny and
    /// huge densities, and a reference density below the floor.
    #[test]
    fn degenerate_cases_are_guarded() {
        let m = SironoPorous { tensile_strength: 1e9, compressive_strength: 1.0, ..study() };
        for (rho, r) in [(1e-6, 100.0), (50.0, 100.0), (1e4, 100.0), (100.0, 1e-9), (100.0, 0.0), (1e-300, 1e-300)] {
            let e = m.equation_of_state(rho, r);
            assert!(e.pressure.is_finite() && e.sound_speed.is_finite() && e.reference_density.is_finite());
            assert!(e.reference_density >= m.reference_density_floor * m.initial_density);
        }
    }

    #[test]
    fn yield_strength_is_the_documented_law() {
        let m = study();
        assert!((m.yield_strength(100.0) - (2.0f64 * 6000.0 * 600.0 / 3.0).sqrt()).abs() < 1e-9);
        // The later code's law: √(Σ T) at ϕ = 1.2, i.e. √(600·1.2⁶ · 6000·1.2⁵).
        let later = SironoPorous { shear_strength_law: ShearStrengthLaw::GeometricMean, ..study() };
        let expected = (600.0 * 1.2f64.powi(6) * 6000.0 * 1.2f64.powi(5)).sqrt();
        assert!((later.yield_strength(120.0) - expected).abs() <= 1e-12 * expected);
        assert!((later.yield_strength(100.0) / m.yield_strength(100.0) - 1.5f64.sqrt()).abs() < 1e-12);
    }

    /// Without compaction history ρ′₀ never moves: loading past the cap follows Σ(ρ), and
    /// unloading retraces the same curve back to ρ₀ (no permanent compaction, path
    /// independent), the tension cap likewise.
    #[test]
    fn recoverable_compaction_retraces_the_loading_curve() {
        let m = SironoPorous { compaction_history: false, ..study() };
        let loaded = m.equation_of_state(200.0, 100.0);
        assert_eq!(loaded.branch, Branch::Compaction);
        assert_eq!(loaded.reference_density, 100.0);
        assert!((loaded.pressure - m.compressive_strength_at(200.0)).abs() <= 1e-12 * loaded.pressure);
        // Whatever ρ′₀ the caller passes, the state depends on ρ alone.
        for r in [100.0, 150.0, 199.0] {
            assert_eq!(m.equation_of_state(150.0, r), m.equation_of_state(150.0, 100.0));
        }
        let back = m.equation_of_state(100.0, loaded.reference_density);
        assert_eq!(back.branch, Branch::Elastic);
        assert!(back.pressure.abs() < 1e-12, "stress free again at ρ₀: {}", back.pressure);
        let stretched = m.equation_of_state(95.0, 100.0);
        assert_eq!(stretched.branch, Branch::Tension);
        assert!((stretched.pressure + m.tensile_strength_at(95.0)).abs() <= 1e-12 * stretched.pressure.abs());
        // The history model moves ρ′₀ on the same path: the switch is what differs.
        assert!(study().equation_of_state(200.0, 100.0).reference_density > 150.0);
    }
}
