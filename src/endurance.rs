//! Endurance-cycle weighting over operating conditions: Σ share_k · X_k for friction powers,
//! worst cases (minimum film, peak pressure) over all conditions and bearings, and the
//! asperity friction energy per hour of the cycle (a wear proxy).
//!
//! This module owns only the arithmetic of the weighting; it knows conditions as plain
//! numbers and must not know films, engines or optimizers.

/// What one operating condition contributes (all bearings summed or worst-cased).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConditionFigures {
    /// Share of the endurance cycle, % (the shares of a cycle sum to 100).
    pub time_share_pct: f64,
    /// Cycle-mean hydraulic friction power, summed over bearings, W.
    pub hydraulic_power_w: f64,
    /// Cycle-mean asperity friction power, summed over bearings, W.
    pub asperity_power_w: f64,
    /// Smallest film over the cycle and bearings, m.
    pub min_h_min_m: f64,
    /// Largest peak film pressure, Pa.
    pub max_p_max_pa: f64,
}

/// Endurance-weighted figures.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnduranceFigures {
    /// Σ share·hydraulic power, W.
    pub hydraulic_power_w: f64,
    /// Σ share·asperity power, W.
    pub asperity_power_w: f64,
    /// Hydraulic + asperity, W.
    pub friction_power_w: f64,
    /// Worst (smallest) film over all conditions, m.
    pub min_h_min_m: f64,
    /// Worst (largest) peak pressure, Pa.
    pub max_p_max_pa: f64,
    /// Asperity friction energy per hour of the endurance cycle, J/h (wear proxy).
    pub asperity_energy_j_per_h: f64,
}

/// Weights conditions by their time shares. With all shares zero every condition weighs
/// equally (a plain mean), so that a study without a cycle still has a figure.
pub fn weigh(conditions: &[ConditionFigures]) -> EnduranceFigures {
    let total: f64 = conditions.iter().map(|c| c.time_share_pct).sum();
    let n = conditions.len().max(1) as f64;
    let w = |c: &ConditionFigures| {
        if total > 0.0 {
            c.time_share_pct / total
        } else {
            1.0 / n
        }
    };
    let mut out = EnduranceFigures {
        min_h_min_m: f64::INFINITY,
        ..Default::default()
    };
    for c in conditions {
        out.hydraulic_power_w += w(c) * c.hydraulic_power_w;
        out.asperity_power_w += w(c) * c.asperity_power_w;
        out.min_h_min_m = out.min_h_min_m.min(c.min_h_min_m);
        out.max_p_max_pa = out.max_p_max_pa.max(c.max_p_max_pa);
    }
    out.friction_power_w = out.hydraulic_power_w + out.asperity_power_w;
    out.asperity_energy_j_per_h = out.asperity_power_w * 3600.0;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_by_share_and_takes_worst_cases() {
        let c = [
            ConditionFigures {
                time_share_pct: 25.0,
                hydraulic_power_w: 100.0,
                asperity_power_w: 1.0,
                min_h_min_m: 2e-6,
                max_p_max_pa: 1e8,
            },
            ConditionFigures {
                time_share_pct: 75.0,
                hydraulic_power_w: 200.0,
                asperity_power_w: 3.0,
                min_h_min_m: 1e-6,
                max_p_max_pa: 5e7,
            },
        ];
        let e = weigh(&c);
        assert!((e.hydraulic_power_w - 175.0).abs() < 1e-12);
        assert!((e.asperity_power_w - 2.5).abs() < 1e-12);
        assert!((e.friction_power_w - 177.5).abs() < 1e-12);
        assert_eq!(e.min_h_min_m, 1e-6);
        assert_eq!(e.max_p_max_pa, 1e8);
        assert!((e.asperity_energy_j_per_h - 9000.0).abs() < 1e-9);
        // No shares: a plain mean.
        let mut z = c;
        z[0].time_share_pct = 0.0;
        z[1].time_share_pct = 0.0;
        assert!((weigh(&z).hydraulic_power_w - 150.0).abs() < 1e-12);
    }
}
