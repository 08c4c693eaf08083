//! Film temperature of a main bearing at an operating condition: the study's `[thermal]`
//! section, and the global heat balance that finds the temperature rise.
//!
//! Two models, as the study chooses:
//! - `given`: the film is isothermal at the supply temperature plus the condition's
//!   `temperature_rise_c`.
//! - `heat_balance`: the rise is found per bearing from a global balance,
//!   (1 − s)·P(T) = ρ(T)·c_p·Q(T)·ΔT_out, with P the cycle-mean friction power (hydraulic +
//!   asperity), Q the cycle-mean oil flow through the bearing (its side leakage), s the share of
//!   the heat conducted to the surroundings (journal, shell, housing) and ΔT_out the outlet
//!   rise; the film's effective temperature is T = T_supply + f·ΔT_out, with f the
//!   `effective_rise_fraction` (½: the mean of inlet and outlet, as in Raimondi–Boyd design
//!   charts). Iterated with the film solution by a bracketing secant method.
//!
//! Limits: one lumped temperature per bearing and condition (no temperature field, no hot
//! spot at the minimum film, no recirculation in the groove); s and f are the user's stated
//! choices, not computed. This module knows nothing of the film solver: the caller evaluates
//! the friction power and flow at a trial temperature.

use super::{parse_grid, StudyError};
use crate::film::Grid;
use serde::{Deserialize, Serialize};

/// How the film temperature is set.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ThermalModel {
    /// Supply temperature + the condition's `temperature_rise_c`.
    #[default]
    Given,
    /// A global heat balance per bearing, iterated with the film solution.
    HeatBalance,
}

/// The `[thermal]` section of a study file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ThermalSpec {
    /// `given` or `heat_balance`.
    #[serde(default)]
    pub model: ThermalModel,
    /// Share s of the friction heat conducted to the surroundings, 0 ≤ s < 1 (0: adiabatic).
    #[serde(default = "default_share")]
    pub share_to_surroundings: f64,
    /// f in T_film = T_supply + f·ΔT_out, 0 < f ≤ 1.
    #[serde(default = "default_fraction")]
    pub effective_rise_fraction: f64,
    /// Specific heat of the oil, J/(kg·K) (mineral and PAO engine oils: 1.9–2.2 kJ/(kg·K)).
    #[serde(default = "default_cp")]
    pub oil_heat_capacity_j_kgk: f64,
    /// Convergence tolerance on the balance, K.
    #[serde(default = "default_tolerance")]
    pub tolerance_k: f64,
    /// Most film evaluations per bearing.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// Grid of the balance iterations (a lumped balance needs no fine film).
    #[serde(default = "default_grid")]
    pub grid: String,
    /// Crank-angle step of the balance iterations, degrees.
    #[serde(default = "default_step")]
    pub step_deg: f64,
    /// Cycles per balance iteration.
    #[serde(default = "default_cycles")]
    pub max_cycles: usize,
    /// With `heat_balance`, a study run (all conditions) also runs every condition and case at
    /// its given rise and reports how much the temperature model changes the comparison of
    /// the cases (about a third more film work).
    #[serde(default)]
    pub compare_with_given: bool,
}

fn default_share() -> f64 {
    0.2
}
fn default_fraction() -> f64 {
    0.5
}
fn default_cp() -> f64 {
    2000.0
}
fn default_tolerance() -> f64 {
    0.2
}
fn default_iterations() -> usize {
    8
}
fn default_grid() -> String {
    "8x64".into()
}
fn default_step() -> f64 {
    8.0
}
fn default_cycles() -> usize {
    3
}

impl Default for ThermalSpec {
    fn default() -> Self {
        Self {
            model: ThermalModel::Given,
            share_to_surroundings: default_share(),
            effective_rise_fraction: default_fraction(),
            oil_heat_capacity_j_kgk: default_cp(),
            tolerance_k: default_tolerance(),
            max_iterations: default_iterations(),
            grid: default_grid(),
            step_deg: default_step(),
            max_cycles: default_cycles(),
            compare_with_given: false,
        }
    }
}

impl ThermalSpec {
    /// Range checks; `invalid(field, value, allowed)` builds the study's error.
    pub(crate) fn validate(
        &self,
        invalid: impl Fn(&str, String, &str) -> StudyError,
    ) -> Result<(), StudyError> {
        let s = self.share_to_surroundings;
        if !(0.0..1.0).contains(&s) {
            return Err(invalid(
                "thermal.share_to_surroundings",
                s.to_string(),
                "0 ≤ s < 1",
            ));
        }
        let f = self.effective_rise_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(invalid(
                "thermal.effective_rise_fraction",
                f.to_string(),
                "0 < f ≤ 1",
            ));
        }
        let cp = self.oil_heat_capacity_j_kgk;
        if !(1000.0..=3000.0).contains(&cp) {
            return Err(invalid(
                "thermal.oil_heat_capacity_j_kgk",
                cp.to_string(),
                "1000 … 3000 J/(kg·K)",
            ));
        }
        if !(self.tolerance_k > 0.0 && self.tolerance_k <= 5.0) {
            return Err(invalid(
                "thermal.tolerance_k",
                self.tolerance_k.to_string(),
                "0 < tolerance ≤ 5 K",
            ));
        }
        if !(2..=50).contains(&self.max_iterations) {
            return Err(invalid(
                "thermal.max_iterations",
                self.max_iterations.to_string(),
                "2 … 50",
            ));
        }
        parse_grid(&self.grid)
            .map_err(|e| invalid("thermal.grid", self.grid.clone(), &e.to_string()))?;
        let st = self.step_deg;
        if !(st > 0.0 && st <= 30.0 && ((720.0 / st).round() * st - 720.0).abs() < 1e-9) {
            return Err(invalid(
                "thermal.step_deg",
                st.to_string(),
                "0 < step ≤ 30 and dividing 720",
            ));
        }
        if !(1..=50).contains(&self.max_cycles) {
            return Err(invalid(
                "thermal.max_cycles",
                self.max_cycles.to_string(),
                "1 … 50",
            ));
        }
        Ok(())
    }

    /// The grid of the balance iterations (validated).
    pub fn balance_grid(&self) -> Grid {
        parse_grid(&self.grid).expect("validated")
    }
}

/// What the film gives at a trial temperature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalancePoint {
    /// Cycle-mean friction power (hydraulic + asperity), W.
    pub power_w: f64,
    /// Cycle-mean oil flow through the bearing, m³/s.
    pub flow_m3_s: f64,
    /// Oil density at the trial temperature, kg/m³.
    pub density_kg_m3: f64,
}

/// A solved heat balance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HeatBalance {
    /// Effective film temperature, °C.
    pub film_temperature_c: f64,
    /// Effective rise over the supply, K.
    pub rise_k: f64,
    /// Outlet rise ΔT_out of the balance, K.
    pub outlet_rise_k: f64,
    /// Film evaluations spent.
    pub evaluations: usize,
    /// |T − T_supply − f·ΔT_out(T)| at the answer, K.
    pub residual_k: f64,
}

/// Why a heat balance has no answer.
#[derive(Debug, thiserror::Error)]
pub enum HeatBalanceError<E: std::error::Error + 'static> {
    /// A film evaluation failed.
    #[error("film at {temperature_c:.1} °C: {source}")]
    Film {
        /// Trial temperature, °C.
        temperature_c: f64,
        /// The evaluation's error.
        #[source]
        source: E,
    },
    /// The film gave no usable flow or power.
    #[error("heat balance at {temperature_c:.1} °C: {reason}")]
    Degenerate {
        /// Trial temperature, °C.
        temperature_c: f64,
        /// What was wrong.
        reason: String,
    },
    /// The iteration did not converge.
    #[error("heat balance not converged in {evaluations} evaluations (residual {residual_k:.2} K > {tolerance_k} K)")]
    NotConverged {
        /// Evaluations spent.
        evaluations: usize,
        /// Best residual, K.
        residual_k: f64,
        /// Tolerance, K.
        tolerance_k: f64,
    },
}

/// Hottest effective film the balance may try, K above the supply (beyond it the oil's data
/// and the isothermal film are meaningless).
const MAX_RISE_K: f64 = 150.0;

/// Solves T = T_supply + f·(1 − s)·P(T)/(ρ(T)·c_p·Q(T)) for the effective film temperature.
///
/// Starts from T_supply + `guess_rise_k`, takes one fixed-point step (which brackets the root
/// whenever the rise falls as the oil thins, the usual case), then false position with the
/// Illinois modification; without a bracket, secant steps inside [T_supply, T_supply + 150 K].
pub fn solve_heat_balance<E: std::error::Error + 'static>(
    supply_c: f64,
    guess_rise_k: f64,
    spec: &ThermalSpec,
    mut eval: impl FnMut(f64) -> Result<BalancePoint, E>,
) -> Result<HeatBalance, HeatBalanceError<E>> {
    let mut evaluations = 0;
    // F(T) = T − T_s − f·ΔT_out(T), with ΔT_out as well.
    let mut residual = |t: f64| -> Result<(f64, f64), HeatBalanceError<E>> {
        evaluations += 1;
        let b = eval(t).map_err(|source| HeatBalanceError::Film {
            temperature_c: t,
            source,
        })?;
        let cap = b.density_kg_m3 * spec.oil_heat_capacity_j_kgk * b.flow_m3_s;
        if !(cap > 0.0 && cap.is_finite() && b.power_w >= 0.0 && b.power_w.is_finite()) {
            return Err(HeatBalanceError::Degenerate {
                temperature_c: t,
                reason: format!(
                    "friction power {:.3e} W, oil flow {:.3e} m³/s, density {:.1} kg/m³",
                    b.power_w, b.flow_m3_s, b.density_kg_m3
                ),
            });
        }
        let outlet = (1.0 - spec.share_to_surroundings) * b.power_w / cap;
        Ok((t - supply_c - spec.effective_rise_fraction * outlet, outlet))
    };
    let lo = supply_c;
    let hi = supply_c + MAX_RISE_K;
    let tol = spec.tolerance_k;
    let done = |t: f64, f: f64, outlet: f64, n: usize| HeatBalance {
        film_temperature_c: t,
        rise_k: t - supply_c,
        outlet_rise_k: outlet,
        evaluations: n,
        residual_k: f.abs(),
    };
    let x0 = (supply_c + guess_rise_k.max(0.0)).min(hi);
    let (f0, o0) = residual(x0)?;
    if f0.abs() <= tol {
        return Ok(done(x0, f0, o0, 1));
    }
    let mut n = 1;
    // The last point, the bracket [negative end, positive end] once found, and which end was
    // replaced last (Illinois: an end kept twice in a row has its residual halved).
    let mut last = (x0, f0);
    let mut bracket: Option<[(f64, f64); 2]> = None;
    let mut replaced: Option<usize> = None;
    let mut best = f0.abs();
    // First a fixed-point step, T₁ = T_s + f·ΔT_out(T₀).
    let mut x = (x0 - f0).clamp(lo, hi);
    loop {
        let (f, outlet) = residual(x)?;
        n += 1;
        if f.abs() <= tol {
            return Ok(done(x, f, outlet, n));
        }
        best = best.min(f.abs());
        if n >= spec.max_iterations {
            return Err(HeatBalanceError::NotConverged {
                evaluations: n,
                residual_k: best,
                tolerance_k: tol,
            });
        }
        let idx = usize::from(f > 0.0);
        match bracket.as_mut() {
            None if f * last.1 < 0.0 => {
                let mut b = [last, last];
                b[idx] = (x, f);
                bracket = Some(b);
            }
            None => {}
            Some(b) => {
                b[idx] = (x, f);
                if replaced == Some(idx) {
                    b[1 - idx].1 *= 0.5;
                }
                replaced = Some(idx);
            }
        }
        let next = match bracket {
            Some([(xa, fa), (xb, fb)]) => (xa * fb - xb * fa) / (fb - fa),
            None if (f - last.1).abs() > 0.0 => x - f * (x - last.0) / (f - last.1),
            None => x - f,
        };
        last = (x, f);
        x = next.clamp(lo, hi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("no film")]
    struct NoFilm;

    fn spec() -> ThermalSpec {
        ThermalSpec {
            model: ThermalModel::HeatBalance,
            ..Default::default()
        }
    }

    #[test]
    fn linear_power_law_has_its_closed_form_root() {
        // P = a − b·(T − T_s), ρ c_p Q = k: T − T_s = g·(a − b·(T − T_s))/k with
        // g = f(1 − s)·… → ΔT = g·a/(k + g·b). Tolerance: the iteration's 0.2 K, but a linear
        // residual is solved exactly by the first false-position step (1e-9 K).
        let s = spec();
        let (a, b, rho, q) = (3000.0, 40.0, 850.0, 2e-5);
        let k = rho * s.oil_heat_capacity_j_kgk * q;
        let g = s.effective_rise_fraction * (1.0 - s.share_to_surroundings);
        let exact = g * a / (k + g * b);
        let hb = solve_heat_balance(100.0, 0.0, &s, |t| {
            Ok::<_, NoFilm>(BalancePoint {
                power_w: a - b * (t - 100.0),
                flow_m3_s: q,
                density_kg_m3: rho,
            })
        })
        .unwrap();
        assert!((hb.rise_k - exact).abs() < 1e-9, "{} vs {exact}", hb.rise_k);
        assert!(hb.evaluations <= 3, "{} evaluations", hb.evaluations);
    }

    #[test]
    fn viscous_power_balance_matches_bisection() {
        // P ∝ η(T) with a Vogel-like fall, Q growing as the oil thins: nonlinear, monotone.
        // Reference: 80 bisections of the same residual (independent of the secant logic).
        let s = ThermalSpec {
            tolerance_k: 0.01,
            ..spec()
        };
        let point = |t: f64| BalancePoint {
            power_w: 4000.0 * (-(t - 90.0) / 25.0).exp(),
            flow_m3_s: 1.5e-5 * (1.0 + 0.01 * (t - 90.0)),
            density_kg_m3: 870.0 * (1.0 - 6.5e-4 * (t - 15.0)),
        };
        let hb = solve_heat_balance(90.0, 10.0, &s, |t| Ok::<_, NoFilm>(point(t))).unwrap();
        let f = |t: f64| {
            let b = point(t);
            t - 90.0
                - s.effective_rise_fraction * (1.0 - s.share_to_surroundings) * b.power_w
                    / (b.density_kg_m3 * s.oil_heat_capacity_j_kgk * b.flow_m3_s)
        };
        let (mut lo, mut hi) = (90.0, 240.0);
        for _ in 0..80 {
            let m = 0.5 * (lo + hi);
            if f(m) < 0.0 {
                lo = m
            } else {
                hi = m
            }
        }
        // The answer's residual is below 0.01 K; its slope dF/dT ≥ 1, so T is within 0.01 K.
        assert!((hb.film_temperature_c - lo).abs() < 0.01, "{hb:?} vs {lo}");
        assert!(hb.evaluations <= 6, "{} evaluations", hb.evaluations);
        // Energy: (1 − s)·P = ρ c_p Q ΔT_out at the answer (1e-12 relative).
        let b = point(hb.film_temperature_c);
        let lhs = (1.0 - s.share_to_surroundings) * b.power_w;
        let rhs = b.density_kg_m3 * s.oil_heat_capacity_j_kgk * b.flow_m3_s * hb.outlet_rise_k;
        assert!((lhs - rhs).abs() < 1e-12 * lhs);
    }

    #[test]
    fn failures_are_reported_not_turned_into_temperatures() {
        let s = spec();
        let e = solve_heat_balance(100.0, 5.0, &s, |_| Err::<BalancePoint, _>(NoFilm));
        assert!(matches!(e, Err(HeatBalanceError::Film { .. })));
        let zero_flow = solve_heat_balance(100.0, 5.0, &s, |_| {
            Ok::<_, NoFilm>(BalancePoint {
                power_w: 100.0,
                flow_m3_s: 0.0,
                density_kg_m3: 850.0,
            })
        });
        assert!(matches!(
            zero_flow,
            Err(HeatBalanceError::Degenerate { .. })
        ));
        // A balance that wants more than the model's range does not converge.
        let hot = solve_heat_balance(100.0, 5.0, &s, |_| {
            Ok::<_, NoFilm>(BalancePoint {
                power_w: 1e9,
                flow_m3_s: 1e-9,
                density_kg_m3: 850.0,
            })
        });
        assert!(matches!(hot, Err(HeatBalanceError::NotConverged { .. })));
    }

    #[test]
    fn validation_names_the_field() {
        let bad = ThermalSpec {
            share_to_surroundings: 1.0,
            ..spec()
        };
        let e = bad
            .validate(|f, v, a| StudyError::Invalid {
                path: "x.toml".into(),
                field: f.into(),
                value: v,
                allowed: a.into(),
            })
            .unwrap_err();
        assert!(
            e.to_string().contains("thermal.share_to_surroundings"),
            "{e}"
        );
    }
}
