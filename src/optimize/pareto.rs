//! Pareto dominance, non-dominated sorting and filtering, crowding distance and the exact 2-D
//! hypervolume. All objectives are minimised.

use super::{Evaluation, Point};

/// Whether objective vector `a` Pareto-dominates `b`: no worse in every objective and better in
/// at least one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (&ai, &bi) in a.iter().zip(b) {
        if ai > bi {
            return false;
        }
        better |= ai < bi;
    }
    better
}

/// Deb's constrained domination (Deb 2002, §V): a feasible point beats an infeasible one; of two
/// infeasible points the one with the smaller total violation wins; two feasible points compare
/// by Pareto dominance. Failed evaluations have infinite violation, so they dominate nothing.
pub fn constrained_dominates(a: &Evaluation, b: &Evaluation) -> bool {
    let (va, vb) = (a.violation(), b.violation());
    match (va == 0.0, vb == 0.0) {
        (true, true) => dominates(&a.objectives, &b.objectives),
        (true, false) => true,
        (false, true) => false,
        (false, false) => va < vb,
    }
}

/// Fast non-dominated sort (Deb 2002, §III-A) of `n` items under the relation
/// `dominates(i, j)`. Returns the fronts in rank order, each with indices ascending.
pub fn non_dominated_sort(n: usize, dominates: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
    let mut dominated_by_me: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut domination_count = vec![0usize; n];
    for i in 0..n {
        for j in (i + 1)..n {
            if dominates(i, j) {
                dominated_by_me[i].push(j);
                domination_count[j] += 1;
            } else if dominates(j, i) {
                dominated_by_me[j].push(i);
                domination_count[i] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| domination_count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominated_by_me[i] {
                domination_count[j] -= 1;
                if domination_count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        fronts.push(std::mem::take(&mut current));
        current = next;
    }
    fronts
}

/// Crowding distance (Deb 2002, §III-B) of a set of objective vectors: per objective, the
/// normalised gap between the two neighbours; boundary points get infinity. Ties in an
/// objective are ordered by index, so the result is deterministic.
pub fn crowding_distance(objectives: &[&[f64]]) -> Vec<f64> {
    let n = objectives.len();
    let mut distance = vec![0.0; n];
    if n == 0 {
        return distance;
    }
    let mut order: Vec<usize> = (0..n).collect();
    for k in 0..objectives[0].len() {
        add_crowding(objectives, k, &mut order, &mut distance);
    }
    distance
}

/// Adds objective `k`'s contribution to the crowding distances.
fn add_crowding(objectives: &[&[f64]], k: usize, order: &mut [usize], distance: &mut [f64]) {
    let value = |i: usize| objectives[i][k];
    order.sort_by(|&a, &b| value(a).total_cmp(&value(b)).then(a.cmp(&b)));
    let (first, last) = (order[0], order[order.len() - 1]);
    distance[first] = f64::INFINITY;
    distance[last] = f64::INFINITY;
    let range = value(last) - value(first);
    if !(range > 0.0 && range.is_finite()) {
        return;
    }
    for w in order.windows(3) {
        distance[w[1]] += (value(w[2]) - value(w[0])) / range;
    }
}

/// Indices of the feasible points whose objectives no other feasible point dominates. Points
/// with identical objective vectors are reported once (the first). Indices ascending.
pub fn non_dominated_indices(points: &[Point]) -> Vec<usize> {
    let feasible: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].evaluation.is_feasible())
        .collect();
    let obj = |i: usize| points[i].evaluation.objectives.as_slice();
    let mut kept = Vec::new();
    'candidate: for (a, &i) in feasible.iter().enumerate() {
        for (b, &j) in feasible.iter().enumerate() {
            if dominates(obj(j), obj(i)) || (b < a && obj(j) == obj(i)) {
                continue 'candidate;
            }
        }
        kept.push(i);
    }
    kept
}

/// The feasible non-dominated subset of `points` (see [`non_dominated_indices`]).
pub fn non_dominated(points: &[Point]) -> Vec<Point> {
    non_dominated_indices(points)
        .into_iter()
        .map(|i| points[i].clone())
        .collect()
}

/// Exact hypervolume of the region dominated by 2-D objective vectors `points` and bounded by
/// `reference` (both minimised). Points not strictly better than the reference in both
/// objectives contribute nothing; dominated points and duplicates are handled.
///
/// # Panics
/// If a point has fewer than two objectives.
pub fn hypervolume_2d<T: AsRef<[f64]>>(points: &[T], reference: [f64; 2]) -> f64 {
    let mut pts: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let p = p.as_ref();
            [p[0], p[1]]
        })
        .filter(|p| p[0] < reference[0] && p[1] < reference[1])
        .collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    // Sweep in increasing f1: each point that lowers the best f2 so far adds the slab between
    // the old and the new best f2, extending from its f1 to the reference.
    let mut best_f2 = reference[1];
    let mut volume = 0.0;
    for p in pts {
        if p[1] < best_f2 {
            volume += (reference[0] - p[0]) * (best_f2 - p[1]);
            best_f2 = p[1];
        }
    }
    volume
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Evaluation;

    #[test]
    fn pareto_dominance() {
        assert!(dominates(&[1.0, 2.0], &[1.0, 3.0]));
        assert!(!dominates(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(!dominates(&[1.0, 3.0], &[2.0, 2.0]));
    }

    #[test]
    fn constrained_domination_rules() {
        let feas_bad = Evaluation::ok(vec![10.0, 10.0], vec![1.0]);
        let infeas_good = Evaluation::ok(vec![0.0, 0.0], vec![-0.1]);
        let infeas_worse = Evaluation::ok(vec![0.0, 0.0], vec![-0.2]);
        let failed = Evaluation::failed("x", 2, 1);
        assert!(constrained_dominates(&feas_bad, &infeas_good));
        assert!(!constrained_dominates(&infeas_good, &feas_bad));
        assert!(constrained_dominates(&infeas_good, &infeas_worse));
        assert!(constrained_dominates(&infeas_worse, &failed));
        assert!(!constrained_dominates(&failed, &failed));
    }

    #[test]
    fn sort_matches_brute_force_ranks() {
        // Pseudo-random points; the rank of a point is 1 + the longest chain of dominators.
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) % 20) as f64
        };
        let pts: Vec<[f64; 2]> = (0..60).map(|_| [next(), next()]).collect();
        let fronts = non_dominated_sort(pts.len(), |i, j| dominates(&pts[i], &pts[j]));
        let mut rank = vec![usize::MAX; pts.len()];
        for (r, f) in fronts.iter().enumerate() {
            for &i in f {
                rank[i] = r;
            }
        }
        assert!(rank.iter().all(|&r| r != usize::MAX));
        for i in 0..pts.len() {
            let expect = (0..pts.len())
                .filter(|&j| dominates(&pts[j], &pts[i]))
                .map(|j| rank[j] + 1)
                .max()
                .unwrap_or(0);
            assert_eq!(rank[i], expect, "point {i}");
        }
    }

    #[test]
    fn crowding_boundaries_infinite_interior_normalised() {
        let pts = [[0.0, 4.0], [1.0, 3.0], [3.0, 1.0], [4.0, 0.0]];
        let refs: Vec<&[f64]> = pts.iter().map(|p| p.as_slice()).collect();
        let d = crowding_distance(&refs);
        assert_eq!(d[0], f64::INFINITY);
        assert_eq!(d[3], f64::INFINITY);
        assert!((d[1] - (3.0 / 4.0 + 3.0 / 4.0)).abs() < 1e-15);
        assert!((d[2] - (3.0 / 4.0 + 3.0 / 4.0)).abs() < 1e-15);
    }

    #[test]
    fn hypervolume_of_staircase() {
        // Three points: union of rectangles to (4,4) = 3*1 + 2*1 + 1*1 + overlaps counted once.
        let pts = vec![
            vec![1.0, 3.0],
            vec![2.0, 2.0],
            vec![3.0, 1.0],
            vec![2.5, 2.5],
        ];
        let hv = hypervolume_2d(&pts, [4.0, 4.0]);
        // Slabs: f2 in [3,4) width 3, [2,3) width 2, [1,2) width 1.
        assert_eq!(hv, 3.0 + 2.0 + 1.0);
        assert_eq!(hypervolume_2d(&[vec![5.0, 0.0]], [4.0, 4.0]), 0.0);
        assert_eq!(hypervolume_2d::<Vec<f64>>(&[], [4.0, 4.0]), 0.0);
    }

    #[test]
    fn filter_keeps_feasible_non_dominated_once() {
        let p = |f: [f64; 2], m: f64| Point {
            x: vec![],
            evaluation: Evaluation::ok(f.to_vec(), vec![m]),
        };
        let pts = vec![
            p([1.0, 3.0], 1.0),
            p([2.0, 2.0], 1.0),
            p([0.0, 0.0], -1.0), // infeasible: ignored even though it dominates all
            p([2.0, 2.0], 0.0),  // duplicate objectives
            p([3.0, 3.0], 1.0),  // dominated
        ];
        assert_eq!(non_dominated_indices(&pts), vec![0, 1]);
    }
}
