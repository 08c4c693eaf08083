//! Designs of experiments inside box bounds: full factorial grids and seeded (maximin) Latin
//! hypercubes. Each design is a `Vec<f64>` of one value per variable.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{validate_bounds, Bounds, OptimizeError, Result};

/// Full factorial design: `levels[k]` equally spaced values of variable `k` from its lower to
/// its upper bound (one level means the midpoint). Designs are in lexicographic order, the last
/// variable varying fastest.
pub fn full_factorial(bounds: &[Bounds], levels: &[usize]) -> Result<Vec<Vec<f64>>> {
    validate_bounds(bounds)?;
    if levels.len() != bounds.len() || levels.contains(&0) {
        return Err(OptimizeError::BadSettings {
            field: "levels",
            reason: format!(
                "need one level count >= 1 per variable ({}), got {levels:?}",
                bounds.len()
            ),
        });
    }
    let total = levels
        .iter()
        .try_fold(1usize, |acc, &l| acc.checked_mul(l))
        .ok_or_else(|| OptimizeError::BadSettings {
            field: "levels",
            reason: "the number of designs overflows".into(),
        })?;
    let value = |k: usize, j: usize| {
        let b = &bounds[k];
        if levels[k] == 1 {
            0.5 * (b.lower + b.upper)
        } else if j + 1 == levels[k] {
            b.upper // exact end point, not lower + span·1 rounded
        } else {
            b.lower + b.span() * j as f64 / (levels[k] - 1) as f64
        }
    };
    let mut designs = Vec::with_capacity(total);
    let mut index = vec![0usize; bounds.len()];
    for _ in 0..total {
        designs.push((0..bounds.len()).map(|k| value(k, index[k])).collect());
        for k in (0..bounds.len()).rev() {
            index[k] += 1;
            if index[k] < levels[k] {
                break;
            }
            index[k] = 0;
        }
    }
    Ok(designs)
}

/// Latin hypercube of `samples` designs (McKay, Beckman & Conover 1979): each variable's range
/// is cut into `samples` equal strata and every stratum holds exactly one design, at a uniform
/// random position. Of `tries` (>= 1) independent hypercubes the one with the largest minimum
/// pairwise distance (in box-scaled units) is returned (maximin, Johnson et al. 1990).
/// Deterministic for a seed.
pub fn latin_hypercube(
    bounds: &[Bounds],
    samples: usize,
    tries: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>> {
    validate_bounds(bounds)?;
    if samples == 0 {
        return Err(OptimizeError::BadSettings {
            field: "samples",
            reason: "must be >= 1".into(),
        });
    }
    if tries == 0 {
        return Err(OptimizeError::BadSettings {
            field: "tries",
            reason: "must be >= 1".into(),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = bounds.len();
    let mut best: Option<(f64, Vec<Vec<f64>>)> = None;
    for _ in 0..tries {
        // Unit-cube coordinates, column by column.
        let mut unit = vec![vec![0.0; n]; samples];
        for k in 0..n {
            let mut strata: Vec<usize> = (0..samples).collect();
            strata.shuffle(&mut rng);
            for (row, &s) in unit.iter_mut().zip(&strata) {
                row[k] = (s as f64 + rng.random::<f64>()) / samples as f64;
            }
        }
        let score = min_distance_sq(&unit);
        if best.as_ref().is_none_or(|(b, _)| score > *b) {
            best = Some((score, unit));
        }
    }
    let (_, unit) = best.expect("tries >= 1");
    Ok(unit
        .into_iter()
        .map(|row| {
            row.iter()
                .zip(bounds)
                .map(|(&u, b)| b.clamp(b.lower + u * b.span()))
                .collect()
        })
        .collect())
}

fn min_distance_sq(points: &[Vec<f64>]) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..points.len() {
        for j in (i + 1)..points.len() {
            let d: f64 = points[i]
                .iter()
                .zip(&points[j])
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            best = best.min(d);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factorial_grid_order_and_end_points() {
        let b = [
            Bounds::new(0.0, 1.0),
            Bounds::new(-0.3, 0.7),
            Bounds::new(2.0, 4.0),
        ];
        let d = full_factorial(&b, &[2, 3, 1]).unwrap();
        assert_eq!(d.len(), 6);
        assert_eq!(d[0], vec![0.0, -0.3, 3.0]);
        assert_eq!(d[1], vec![0.0, 0.2, 3.0]);
        assert_eq!(d[2], vec![0.0, 0.7, 3.0]);
        assert_eq!(d[5], vec![1.0, 0.7, 3.0]);
        assert!(full_factorial(&b, &[2, 0, 1]).is_err());
        assert!(full_factorial(&b, &[2, 2]).is_err());
    }

    #[test]
    fn latin_hypercube_one_per_stratum_and_seeded() {
        let b = [
            Bounds::new(0.0, 10.0),
            Bounds::new(-1.0, 1.0),
            Bounds::new(5.0, 5.0),
        ];
        let n = 17;
        let d = latin_hypercube(&b, n, 5, 42).unwrap();
        assert_eq!(d.len(), n);
        for k in 0..2 {
            let mut seen = vec![false; n];
            for row in &d {
                let u = (row[k] - b[k].lower) / b[k].span();
                let s = ((u * n as f64).floor() as usize).min(n - 1);
                assert!(!seen[s], "stratum {s} of variable {k} used twice");
                seen[s] = true;
            }
        }
        assert!(d.iter().all(|r| r[2] == 5.0));
        assert_eq!(d, latin_hypercube(&b, n, 5, 42).unwrap());
        assert_ne!(d, latin_hypercube(&b, n, 5, 43).unwrap());
    }

    #[test]
    fn maximin_does_not_get_worse_with_more_tries() {
        let b = [Bounds::new(0.0, 1.0); 2];
        let unit = |d: Vec<Vec<f64>>| min_distance_sq(&d);
        // The first try is shared (same seed), so more tries can only keep or raise the score.
        let one = unit(latin_hypercube(&b, 10, 1, 9).unwrap());
        let many = unit(latin_hypercube(&b, 10, 50, 9).unwrap());
        assert!(many >= one);
        assert!(many > 0.0);
    }
}
