//! Local relaxation of cavitation fronts between Newton iterations.
//!
//! Why: in the semismooth Newton iteration a reformation front (cavitated oil upstream,
//! pressurised film downstream) that has to move upstream advances exactly one cell per
//! iteration. A cavitated cell's linearized equation sees the pressure of its neighbour only
//! through that neighbour's Poiseuille backflow, and the cell beyond it sees nothing until the
//! next iteration. A time step that moves such a front by several cells then spends as many
//! iterations (and factorizations) on it (BENCHMARKS.md session 19).
//!
//! With its neighbours held, one cell's residual is R(u) = A·p(u) + C·θ(u) − S. A (the
//! cell's conductances) and C (its Couette outflow and storage) are positive, so R increases
//! monotonically in u and has one root, in closed form on either branch. Solving the front
//! cells with a large residual this way, and then their neighbours whose residual the change
//! made large (a worklist, nonlinear Gauss–Seidel), carries a front as far as the local
//! balances want in one pass. The following Newton iteration then starts from a better
//! cavitation set. It is applied after the step predictor (over-relaxed, at a threshold
//! chosen by trials: [`PredictorRelaxTuning`]), and after Newton updates that changed some
//! cell's branch. It changes the path of the iteration, not the converged film.
//! Only for rigid shells: with an elastic one a cell's gap depends on its own pressure.
//!
//! Why not everywhere: Gauss–Seidel is a poor solver of the smooth part of the error, and
//! relaxing cells inside a zone undoes the Newton update there (see [`FilmSolver::at_front`]).

use super::{FilmSolver, JM, JP, KAPPA, KM, KP, NONE};

/// Cells relaxed after a Newton update: residual above this fraction of the residual scale.
/// Tuned with [`AFTER_PREDICTOR`] on one bearing (24 × 240, synthetic diagram, 1° and 4°
/// steps), the crank train (12 × 120, 4°) and a load rotating at half the journal speed
/// (8 × 64, 8°; the film collapses into the asperities). 1e-4 took more iterations. 1e-5
/// until the predictor's relaxation over-relaxed (session 34); with it, 1e-6 took fewer
/// (factorizations per cycle, 24 × 240 at 1°: 1614 → 1591) and 1e-7 no fewer.
const AFTER_UPDATE: f64 = 1e-6;
/// The relaxations after the step predictor (extrapolated film) that
/// [`PredictorRelaxTuning`] chooses from, as (threshold, over-relaxation factor), largest
/// threshold first.
///
/// Thresholds: which is best depends on the film and the step: cells left on the wrong
/// branch by each, means over a cycle (session 33, no over-relaxation): 24 × 240 at 1° 19.4
/// / 13.7 / 11.0 (none: 16.8), at 4° 69.9 / 64.2 / 72.4, 12 × 120 at 4° 13.4 / 15.0 / 19.3,
/// 6 × 60 at 1° 0.69 / 0.71 / 1.06; and the best of the three step by step is better than
/// any one throughout (8.1, 47, 9.0 and 0.32). 1e-2 alone was the setting until then
/// (BENCHMARKS.md session 19, when every cell with a large residual was relaxed). A fourth
/// candidate at 1e-1 gained nothing.
///
/// Over-relaxation: a pressurised cell whose root is pressurised moves this multiple of the
/// way to it (a cavitated one goes to its root). The front cells' pressures are coupled
/// along the front like an elliptic problem, which Gauss–Seidel smooths slowly; the factor
/// carries them further per local solve. Factorizations per cycle (24 × 240 at 1° / 4°,
/// 12 × 120 at 4°; the fine cycles of a run to periodicity) for one factor on all three of
/// 1.0 / 1.2 / 1.3 / 1.4 / 1.5: 1755 / 1679 / 1651 / 1629 / 1647, 757 / 698 / 652 / 645 /
/// 635, 478 / 477 / 469 / 472 / 475, 1723 + 1051 / 1641 + 1030 / 1596 + 1032 / 1581 + 1039
/// / 1609 + 1042; then 1.5 at 1e-3 alone: 1614, 636, 466, 1583 + 1030 (1.7: 1611, 624, 466,
/// 1556 + 1028 but 6 × 60 worse; 1.5 at 1e-2 or 1e-4 no better). Over-relaxing cavitated
/// cells too was worse (1671, 687, 475 at 1.3). After a Newton update over-relaxation took
/// more iterations (1992 and 2086 at 1.2 and 1.4 against 1953, session 33's code): that
/// relaxation stays plain. BENCHMARKS.md session 34.
const AFTER_PREDICTOR: [(f64, f64); 3] = [(1e-2, 1.3), (1e-3, 1.5), (1e-4, 1.3)];
/// Steps between two trials of every threshold of [`AFTER_PREDICTOR`].
const TRIAL_EVERY: usize = 16;
/// Weight of the latest trial in the thresholds' scores (a moving average over about four
/// trials, so that the choice follows the engine cycle's phases).
const TRIAL_WEIGHT: f64 = 0.25;

/// How the relaxation after the step predictor picks its threshold from [`AFTER_PREDICTOR`]:
/// every [`TRIAL_EVERY`] steps it relaxes the predicted film at each of them, keeps the
/// branches each left, and once the step has converged scores each by the cells it left on
/// the wrong branch (a front cell the relaxation moves the wrong way costs the Newton
/// iteration what a misplaced front does, an iteration or more). The steps in between use the
/// threshold with the lowest score. Deterministic: the choice depends only on the films the
/// workspace has solved. The iteration's path changes, not its converged films.
#[derive(Clone, Debug, Default)]
pub(super) struct PredictorRelaxTuning {
    /// Moving average of the wrong-branch cells per threshold (`None` before a trial).
    score: Option<[f64; 3]>,
    /// The threshold in use (index into [`AFTER_PREDICTOR`]).
    current: usize,
    /// Steps until the next trial.
    countdown: usize,
    /// The running step's trial: each threshold's branches (bit c % 64 of word c / 64: cell c
    /// pressurised), until the step converges.
    trial: Option<[Vec<u64>; 3]>,
}

/// The branches of `u` as bits (bit c % 64 of word c / 64 set: cell c pressurised).
fn branch_bits(u: &[f64], bits: &mut Vec<u64>) {
    bits.clear();
    bits.extend(u.chunks(64).map(|w| {
        w.iter()
            .enumerate()
            .fold(0u64, |m, (k, &x)| m | (u64::from(x >= 0.0) << k))
    }));
}

/// Newton updates per bearing step that are followed by a relaxation. A front is carried
/// early in the step. Later, once the forces balance, the crank train iterates the films in
/// place, and relaxing there can set up a two-cycle with the Newton update. On 24 × 240 that
/// sent 45 steps of a run to the nested fallback, against 4 without relaxation. Factorizations
/// per cycle (one bearing 1° / 4°) and crank-train Newton iterations (12 × 120, 4°) for
/// 1 / 2 / 3 / 5 / every update: 2110 / 2046 / 2040 / 2040 / 2040, 825 / 902 / 770 / 764 /
/// 762, 886 / 788 / 758 / 750 / 750.
pub(super) const UPDATES_RELAXED: usize = 3;

impl FilmSolver {
    /// [`Self::relax_fronts`] after the step predictor, when the settings ask for it, at the
    /// threshold [`PredictorRelaxTuning`] chooses (at each of them in a trial step).
    pub(super) fn relax_after_predictor(&mut self) {
        if !self.settings.relax_fronts {
            return;
        }
        let n = self.u.len();
        let mut tuning = std::mem::take(&mut self.predictor_relax);
        if tuning.countdown > 0 {
            tuning.countdown -= 1;
            tuning.trial = None;
            let (threshold, omega) = AFTER_PREDICTOR[tuning.current];
            self.relax_fronts(threshold, omega, n);
        } else {
            tuning.countdown = TRIAL_EVERY - 1;
            let predicted = self.u.clone();
            let mut kept = Vec::new();
            let mut trial: [Vec<u64>; 3] = Default::default();
            for (i, (&(threshold, omega), bits)) in
                AFTER_PREDICTOR.iter().zip(&mut trial).enumerate()
            {
                self.u.copy_from_slice(&predicted);
                self.relax_fronts(threshold, omega, n);
                branch_bits(&self.u, bits);
                if i == tuning.current {
                    kept = self.u.clone();
                }
            }
            self.u = kept;
            tuning.trial = Some(trial);
        }
        self.predictor_relax = tuning;
    }

    /// Scores the running step's trial of the predictor's relaxation thresholds against its
    /// converged film (the current one), and chooses the threshold for the next steps.
    pub(super) fn score_predictor_trial(&mut self) {
        let Some(trial) = self.predictor_relax.trial.take() else {
            return;
        };
        let mut now = Vec::new();
        branch_bits(&self.u, &mut now);
        if trial.iter().any(|b| b.len() != now.len()) {
            return;
        }
        let wrong = trial.map(|b| {
            b.iter()
                .zip(&now)
                .map(|(a, c)| (a ^ c).count_ones())
                .sum::<u32>() as f64
        });
        let tuning = &mut self.predictor_relax;
        let score = match tuning.score {
            Some(s) => std::array::from_fn(|i| s[i] + TRIAL_WEIGHT * (wrong[i] - s[i])),
            None => wrong,
        };
        tuning.score = Some(score);
        // The lowest score; on a tie the larger threshold (fewer local solves).
        tuning.current = (0..3).fold(0, |best, i| if score[i] < score[best] { i } else { best });
    }

    /// Drops the running step's trial (the step failed or was abandoned).
    pub(super) fn drop_predictor_trial(&mut self) {
        self.predictor_relax.trial = None;
    }

    /// [`Self::relax_fronts`] after a Newton update that changed the branch of `flips` cells,
    /// for the first [`UPDATES_RELAXED`] updates of a step, when the settings ask for it. Not
    /// once the cavitation set has settled: the iteration then converges quadratically, and a
    /// relaxed cell that changed branch would cost the stale LU the next solve could have
    /// reused.
    pub(super) fn relax_after_update(&mut self, flips: usize) {
        if self.settings.relax_fronts && flips > 0 && self.relax_updates_left > 0 {
            self.relax_updates_left -= 1;
            let n = self.u.len();
            self.relax_fronts(AFTER_UPDATE, 1.0, n);
        }
    }

    /// Relaxes the front cells ([`Self::at_front`]) whose residual exceeds `threshold` of the
    /// residual scale, and the front cells next to them that the change pushes beyond it, at
    /// most `budget` local solves; returns how many cells changed branch. A pressurised cell
    /// whose root is pressurised moves `omega` times the way to it (over-relaxation for
    /// `omega` > 1; 1: to the root). Leaves `res` as it was, stale once a cell has moved (the
    /// caller recomputes it).
    pub(super) fn relax_fronts(&mut self, threshold: f64, omega: f64, budget: usize) -> usize {
        if self.compliance.is_some() || self.fe.is_some() {
            return 0;
        }
        // The scale and the residuals of the front cells alone: the same values and so the
        // same queue as a whole residual pass, for about a third of its cost. The scale is
        // worked out on the pool's other core (from its copy of the coefficients) while this
        // one finds the front cells and their residuals (the two were a third of a
        // relaxation's time, BENCHMARKS.md session 32).
        let mut mask = std::mem::take(&mut self.relax_side);
        let mut front = std::mem::take(&mut self.relax_front);
        front.clear();
        let this = &*self;
        let nz = self.nz;
        let ((), scale) = super::beside(
            || {
                this.for_front_cells(&mut mask, nz <= 64, |c| {
                    if !this.is_supply[c] {
                        front.push((c, this.cell_residual(c)));
                    }
                })
            },
            || this.residual_scale_from(this.helper_flow()),
        );
        self.relax_side = mask;
        let limit = threshold * scale;
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        let n = nz * nc;
        let (beta, a0) = match &self.transient {
            Some(tr) => (self.storage_coefficient(tr.dt_s), tr.a0()),
            None => (0.0, 0.0),
        };
        // The workspaces of the last call (all false / empty), in one pass.
        let mut queued = std::mem::take(&mut self.relax_queued);
        queued.clear();
        queued.resize(n, false);
        let mut queue = std::mem::take(&mut self.relax_queue);
        queue.clear();
        // The residuals this call knows (cell c's in `known[c]` when `stamp[c]` is this call's
        // number), kept up to date as neighbours move: a change of u_c changes a neighbour's
        // residual by one coupling term times the change of p(u_c) or θ(u_c), a few loads
        // against the twenty of its local balance anew (four of those per local solve were
        // most of a relaxation's time, and the relaxation after the predictor does up to a
        // thousand solves at its smallest threshold).
        let mut known = std::mem::take(&mut self.relax_known);
        let mut stamp = std::mem::take(&mut self.relax_stamp);
        known.resize(n, 0.0);
        stamp.resize(n, 0);
        self.relax_calls = self.relax_calls.wrapping_add(1);
        if self.relax_calls == 0 {
            stamp.fill(0);
            self.relax_calls = 1;
        }
        let call = self.relax_calls;
        for &(c, r) in &front {
            known[c] = r;
            stamp[c] = call;
            if r.abs() > limit {
                queued[c] = true;
                queue.push_back(c);
            }
        }
        self.relax_front = front;
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let storage = beta * a0;
        let mut flips = 0;
        let mut solves = 0;
        while let Some(c) = queue.pop_front() {
            queued[c] = false;
            if solves >= budget {
                break;
            }
            solves += 1;
            let (a, cc, rhs) = self.local_balance(c, storage);
            if !(a > 0.0 && cc > 0.0) {
                continue;
            }
            // The root of A·p(u) + C·θ(u) = S: pressurised when a full film cannot take what
            // arrives, else cavitated with the fill that balances it.
            let root = if rhs >= cc {
                (rhs - cc) / a
            } else {
                (rhs / cc - 1.0) / KAPPA
            };
            let old = self.u[c];
            // Over-relaxed, the cell keeps a residual.
            let (new, r_new) = if old >= 0.0 && root >= 0.0 && omega != 1.0 {
                // (It may overshoot into cavitation: held at the kink instead, 1674 against
                // 1651 factorizations at 1° on 24 × 240.)
                let new = old + omega * (root - old);
                (new, a * pp(new) + cc * th(new) - rhs)
            } else {
                (root, 0.0)
            };
            if (old >= 0.0) != (new >= 0.0) {
                flips += 1;
            }
            self.u[c] = new;
            known[c] = r_new;
            stamp[c] = call;
            // What the neighbours' balances hold of u_c (see `local_balance`): the θ-face
            // terms downstream (t_th and a_th of c's own face) and upstream (the neighbour's
            // face), the axial faces' conductances between the two rows.
            let (dp, dth) = (pp(new) - pp(old), th(new) - th(old));
            let j = self.cell_column[c] as usize;
            let face = j * (nz + 1) + (c - j * nz);
            let near = self.pattern.neighbours[c];
            for (d, &m) in near.iter().enumerate().take(KP + 1).skip(JM) {
                if m == NONE || self.is_supply[m] {
                    continue;
                }
                if stamp[m] == call {
                    let flow = &self.flow;
                    known[m] -= match d {
                        JM => flow.t_th[m] * dp,
                        JP => flow.t_th[c] * dp + flow.a_th[c] * dth,
                        KM => flow.t_z[face] * dp,
                        _ => flow.t_z[face + 1] * dp,
                    };
                }
                // Queued: a front cell whose residual exceeds the limit. A residual already
                // known is tested first (cheaper than the front test); one not yet known is
                // worked out for front cells only.
                if queued[m] || (stamp[m] == call && known[m].abs() <= limit) {
                    continue;
                }
                if !self.at_front(m) {
                    continue;
                }
                if stamp[m] != call {
                    known[m] = self.local_residual(m, storage);
                    stamp[m] = call;
                }
                if known[m].abs() > limit {
                    queue.push_back(m);
                    queued[m] = true;
                }
            }
        }
        self.relax_queued = queued;
        self.relax_queue = queue;
        self.relax_known = known;
        self.relax_stamp = stamp;
        flips
    }

    /// Calls `visit` with every front cell ([`Self::at_front`]) in the cells' order. With
    /// `by_masks` (n_axial ≤ 64) a column of cells at a time, on masks of its cells' branches
    /// in `mask` (bit k set: row k pressurised): a call of `at_front` per cell cost more than
    /// the residual pass the relaxation no longer makes.
    fn for_front_cells(&self, mask: &mut Vec<u64>, by_masks: bool, mut visit: impl FnMut(usize)) {
        let (nz, nc) = (self.nz, self.problem.grid.n_circ);
        if !by_masks {
            (0..nz * nc).filter(|&c| self.at_front(c)).for_each(visit);
            return;
        }
        assert!(nz <= 64, "a column of {nz} cells in a 64-bit mask");
        mask.clear();
        mask.extend(self.u.chunks_exact(nz).map(|col| {
            col.iter()
                .enumerate()
                .fold(0u64, |m, (k, &x)| m | (u64::from(x >= 0.0) << k))
        }));
        let rows = if nz == 64 { u64::MAX } else { (1u64 << nz) - 1 };
        for j in 0..nc {
            let at = |by: usize| mask[(j + by) % nc];
            let s = mask[j];
            // Across: the columns one and two either side; along: rows k ∓ 1.
            let mut front = (s ^ at(nc - 1)) | (s ^ at(1)) | (s ^ at(nc - 2)) | (s ^ at(2));
            front |= ((s ^ (s << 1)) & !1) | ((s ^ (s >> 1)) & (rows >> 1));
            front &= rows;
            while front != 0 {
                visit(j * nz + front.trailing_zeros() as usize);
                front &= front - 1;
            }
        }
    }

    /// True when a cell within two around the circumference or one across is on the other
    /// branch than cell c (pressurised against cavitated): the cells a front passes through.
    /// Cells inside a pressurised or a cavitated zone are left to the Newton iteration, whose
    /// update a relaxation there would undo: relaxing every cell with a large residual stalled
    /// a step of the default engine's MB6 (8 × 64, 8°, tests/engine_symmetry.rs) for 40
    /// iterations. Two cells around rather than one: 2040 against 2108 factorizations over a
    /// 1° cycle at 24 × 240 (2380 without relaxation, 1832 relaxing every cell).
    fn at_front(&self, c: usize) -> bool {
        let nb = &self.pattern.neighbours;
        let side = self.u[c] >= 0.0;
        let other = |m: usize| m != NONE && (self.u[m] >= 0.0) != side;
        let [_, jm, jp, km, kp] = nb[c];
        other(jm) || other(jp) || other(km) || other(kp) || other(nb[jm][JM]) || other(nb[jp][JP])
    }

    /// Cell c's residual A·p(u_c) + C·θ(u_c) − S from its local balance
    /// ([`Self::local_balance`], same `storage`).
    fn local_residual(&self, c: usize, storage: f64) -> f64 {
        let (a, cc, rhs) = self.local_balance(c, storage);
        let u = self.u[c];
        let th = if u < 0.0 { 1.0 + KAPPA * u } else { 1.0 };
        a * u.max(0.0) + cc * th - rhs
    }

    /// [A, C, S] of cell c's residual A·p(u_c) + C·θ(u_c) − S with its neighbours as they are
    /// now (the terms of [`FilmSolver::residual`] that hold u_c, and the rest); `storage` is
    /// the storage term's coefficient times its leading factor (0 outside a transient).
    fn local_balance(&self, c: usize, storage: f64) -> (f64, f64, f64) {
        let pp = |x: f64| x.max(0.0);
        let th = |x: f64| if x < 0.0 { 1.0 + KAPPA * x } else { 1.0 };
        let nz = self.nz;
        // (A table lookup: the division was a fifth of the relaxation's time.)
        let j = self.cell_column[c] as usize;
        let k = c - j * nz;
        let [_, b, d, km, kp] = self.pattern.neighbours[c];
        let base = j * (nz + 1);
        let (tz_lo, tz_hi) = (self.flow.t_z[base + k], self.flow.t_z[base + k + 1]);
        let u = &self.u;
        let a = self.flow.t_th[c] + self.flow.t_th[b] + tz_lo + tz_hi;
        let cc = self.flow.a_th[c] + storage * self.flow.ht_cell[c];
        let mut rhs = self.flow.t_th[c] * pp(u[d])
            + self.flow.t_th[b] * pp(u[b])
            + self.flow.a_th[b] * th(u[b]);
        if let Some(tr) = &self.transient {
            if storage > 0.0 {
                rhs += storage / tr.a0() * tr.history(c);
            }
        }
        if km != NONE {
            rhs += tz_lo * pp(u[km]);
        }
        if kp != NONE {
            rhs += tz_hi * pp(u[kp]);
        }
        (a, cc, rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_steady_and_steps, solved_film};
    use super::*;
    use crate::film::{FilmProblem, FilmSettings, Grid, JournalState};

    /// `cell_residual` and `residual_scale` are `residual`'s entry and scale to the bit, on
    /// the mirror half and the full grid, in a steady solve, a backward-Euler step and BDF2
    /// steps, at a state with fronts everywhere (the relaxation's queue depends on them).
    #[test]
    fn a_cell_residual_is_the_residual_pass_entry_to_the_bit() {
        for mirror in [true, false] {
            let (mut film, c) = solved_film(mirror);
            // Mostly cavitated, and mostly pressurised (where a cell's sum has three or more
            // non-zero terms, their order shows in the last bit).
            let check = |film: &mut FilmSolver, what: &str| {
                for offset in [-0.1, 0.2] {
                    let kept = film.u.clone();
                    for (i, u) in film.u.iter_mut().enumerate() {
                        *u += 0.3 * ((i as f64) * 0.37).sin() + offset;
                    }
                    film.impose_supply();
                    let (_, scale) = film.residual();
                    assert_eq!(
                        film.residual_scale_from(&film.flow).to_bits(),
                        scale.to_bits(),
                        "{what}"
                    );
                    for cell in 0..film.u.len() {
                        assert_eq!(
                            film.cell_residual(cell).to_bits(),
                            film.res[cell].to_bits(),
                            "{what}, mirror {mirror}, offset {offset}, cell {cell}"
                        );
                    }
                    film.u = kept;
                }
            };
            let steps = ["backward Euler", "BDF2", "BDF2 again"];
            check_steady_and_steps(&mut film, c, &steps, check);
        }
    }

    /// The residuals a relaxation keeps up to date as cells move are their local balances
    /// anew, to round-off (each kept one has seen every change of its neighbours), in a
    /// steady film and backward-Euler and BDF2 steps, on the mirror half and the full grid.
    #[test]
    fn the_kept_residuals_are_the_local_balances_anew() {
        for mirror in [true, false] {
            let (mut film, c) = solved_film(mirror);
            let check = |film: &mut FilmSolver, what: &str| {
                let solved = film.u.clone();
                // Plain and over-relaxed (where a solved cell keeps a residual).
                for omega in [1.0, AFTER_PREDICTOR[1].1] {
                    film.u.copy_from_slice(&solved);
                    for (i, u) in film.u.iter_mut().enumerate() {
                        *u += 0.3 * ((i as f64) * 0.37).sin() - 0.05;
                    }
                    film.impose_supply();
                    let n = film.u.len();
                    let flips = film.relax_fronts(1e-4, omega, n);
                    assert!(flips > 0);
                    let (_, scale) = film.residual();
                    let storage = film
                        .transient
                        .as_ref()
                        .map_or(0.0, |tr| film.storage_coefficient(tr.dt_s) * tr.a0());
                    let mut kept = 0;
                    for cell in 0..n {
                        if film.relax_stamp[cell] != film.relax_calls {
                            continue;
                        }
                        kept += 1;
                        let r = film.local_residual(cell, storage);
                        // Sums of a few terms each updated a few times: round-off of the scale.
                        assert!(
                            (r - film.relax_known[cell]).abs() <= 1e-12 * scale,
                            "mirror {mirror}, {what}, omega {omega}, cell {cell}: {r} vs {}",
                            film.relax_known[cell]
                        );
                    }
                    assert!(kept > 50, "{kept} residuals kept");
                }
                film.u = solved;
            };
            check_steady_and_steps(&mut film, c, &["backward Euler", "BDF2"], check);
        }
    }

    /// A trial of the predictor's relaxation thresholds leaves the film the threshold in use
    /// leaves by itself (to the bit: the trial changes which threshold later steps use, not
    /// the step it runs in), and keeps each threshold's branches; a step that fails drops them.
    #[test]
    fn a_trial_step_leaves_the_film_of_the_threshold_in_use() {
        for current in 0..3 {
            let (mut film, _) = solved_film(true);
            for (i, u) in film.u.iter_mut().enumerate() {
                *u += 0.3 * ((i as f64) * 0.37).sin() - 0.05;
            }
            film.impose_supply();
            let predicted = film.u.clone();
            film.predictor_relax.current = current;
            film.predictor_relax.countdown = 1;
            film.relax_after_predictor();
            let alone = film.u.clone();
            assert!(film.predictor_relax.trial.is_none());
            assert_eq!(film.predictor_relax.countdown, 0);
            assert_ne!(alone, predicted, "the relaxation moved nothing");
            film.u.copy_from_slice(&predicted);
            film.relax_after_predictor();
            let bits = |u: &[f64]| u.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&film.u), bits(&alone), "threshold {current}");
            assert_eq!(film.predictor_relax.countdown, TRIAL_EVERY - 1);
            let trial = film.predictor_relax.trial.clone().expect("a trial");
            let mut own = Vec::new();
            branch_bits(&alone, &mut own);
            assert_eq!(trial[current], own);
            // The three thresholds relax different sets of cells here.
            assert!(trial[0] != trial[1] || trial[1] != trial[2]);
            film.drop_predictor_trial();
            assert!(film.predictor_relax.trial.is_none());
        }
    }

    /// The scores count each threshold's cells on the other branch than the converged film,
    /// averaged over trials, and the lowest chooses (the larger threshold on a tie).
    #[test]
    fn the_threshold_with_the_fewest_wrong_cells_is_chosen() {
        let (mut film, _) = solved_film(true);
        let mut converged = Vec::new();
        branch_bits(&film.u, &mut converged);
        let n = film.u.len();
        // `wrong[i]` cells flipped against the converged film, spread over the words.
        let trial_with = |wrong: [usize; 3]| {
            wrong.map(|k| {
                let mut b = converged.clone();
                for c in (0..n).step_by(7).take(k) {
                    b[c / 64] ^= 1 << (c % 64);
                }
                b
            })
        };
        let score = |film: &mut FilmSolver, wrong: [usize; 3]| {
            film.predictor_relax.trial = Some(trial_with(wrong));
            film.score_predictor_trial();
            assert!(film.predictor_relax.trial.is_none());
            (
                film.predictor_relax.score.unwrap(),
                film.predictor_relax.current,
            )
        };
        assert_eq!(score(&mut film, [5, 2, 3]), ([5.0, 2.0, 3.0], 1));
        // One trial that favours the smallest threshold moves each score a quarter of the way.
        let (s, current) = score(&mut film, [9, 10, 0]);
        assert_eq!(s, [6.0, 4.0, 2.25]);
        assert_eq!(current, 2);
        // Ties go to the larger threshold.
        film.predictor_relax.score = None;
        assert_eq!(score(&mut film, [4, 4, 4]).1, 0);
        assert_eq!(score(&mut film, [6, 1, 1]).1, 1);
    }

    /// The front cells by columns' masks are `at_front`'s, in the same order, on the mirror
    /// half and the full grid of a state with fronts everywhere.
    #[test]
    fn the_front_cells_by_masks_are_at_front_s() {
        for mirror in [true, false] {
            let (mut film, _) = solved_film(mirror);
            for (i, u) in film.u.iter_mut().enumerate() {
                *u += 0.3 * ((i as f64) * 0.37).sin();
            }
            let (mut by_cell, mut by_masks) = (Vec::new(), Vec::new());
            let mut mask = Vec::new();
            film.for_front_cells(&mut mask, false, |c| by_cell.push(c));
            film.for_front_cells(&mut mask, true, |c| by_masks.push(c));
            assert!(by_cell.len() > 50 && by_cell.len() < film.u.len() - 50);
            assert_eq!(by_cell, by_masks, "mirror {mirror}");
        }
    }

    /// The local balance is the residual: at an arbitrary mix of pressurised and cavitated
    /// cells in a transient step (storage and history included, mirror half grid), A·p + C·θ
    /// − S of every cell equals `residual`'s entry to round-off.
    #[test]
    fn the_local_balance_of_a_cell_is_its_residual() {
        let p = FilmProblem::representative_main_bearing(Grid {
            n_axial: 8,
            n_circ: 64,
        });
        let c = p.geometry.clearance_m;
        let mut film = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
        let s = JournalState::at(0.3 * c, -0.6 * c);
        film.solve(&s).unwrap();
        film.begin_transient(2e-4).unwrap();
        let s1 = JournalState::at(0.35 * c, -0.62 * c);
        film.solve(&s1).unwrap();
        film.accept_step();
        // A state the Newton iteration never sees: fronts in the wrong places.
        for (i, u) in film.u.iter_mut().enumerate() {
            *u += 0.3 * ((i as f64) * 0.37).sin() - 0.1;
        }
        film.impose_supply();
        let (_, scale) = film.residual();
        let tr = film.transient.as_ref().unwrap();
        let storage = film.storage_coefficient(tr.dt_s) * tr.a0();
        let (mut pressurised, mut cavitated) = (0, 0);
        for cell in 0..film.u.len() {
            if film.is_supply[cell] {
                continue;
            }
            let r = film.local_residual(cell, storage);
            let u = film.u[cell];
            assert!(
                (r - film.res[cell]).abs() <= 1e-12 * scale,
                "cell {cell}: {r} vs {}",
                film.res[cell]
            );
            if u >= 0.0 {
                pressurised += 1;
            } else {
                cavitated += 1;
            }
        }
        assert!(
            pressurised > 50 && cavitated > 50,
            "{pressurised} {cavitated}"
        );
    }
}
