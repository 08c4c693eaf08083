//! What carries a main journal: the [`JournalSupport`] trait, its oil-film implementation on
//! [`FilmSolver`], and [`LinearSupport`] (linear springs) for limit checks.

use crate::film::{
    solve_equilibrium, EquilibriumSettings, FilmError, FilmLinearization, FilmSolution, FilmSolver,
    JournalState, LoadTarget, Sensitivities, SensitivityMode, TransientCheckpoint,
};

/// A main-journal support as the crank train sees it: given the journal's state (mid-plane
/// eccentricity and tilts, in the bearing frame of [`crate::film`]) at the end of the current
/// implicit time step, the force and moments the journal puts on it and their derivatives.
///
/// The crank train calls, in order: [`JournalSupport::rest_position`] (a starting position
/// under a load), [`JournalSupport::start`] (the time step, from that state), then per time
/// step any number of [`JournalSupport::respond`] trials followed by one
/// [`JournalSupport::accept`].
pub trait JournalSupport: Send {
    /// A saved transient state (old time levels), to return to after failed sub-steps.
    type Checkpoint: Send;

    /// Where the journal sits in steady running under `load_n` (N, the force the journal puts
    /// on the support), aligned; a best effort (the cycle's first steps settle it).
    fn rest_position(&mut self, load_n: [f64; 2]) -> JournalState;

    /// Starts implicit time steps of `dt_s` from the steady solution at `state`.
    fn start(&mut self, state: &JournalState, dt_s: f64) -> Result<(), FilmError>;

    /// The same support on a coarser grid, for start-up cycles ([`Self::start_from`]);
    /// `None` (the default) when there is none.
    fn half_grid_copy(&self) -> Option<Self>
    where
        Self: Sized,
    {
        None
    }

    /// Starts implicit time steps of `dt_s` from where `coarse`, a [`Self::half_grid_copy`]
    /// of this support, ended its start-up cycles (its state and history carried over). The
    /// default refuses, and the caller then starts the support cold.
    fn start_from(&mut self, _coarse: &Self, _dt_s: f64) -> Result<(), FilmError>
    where
        Self: Sized,
    {
        Err(FilmError::InvalidInput {
            field: "transient start",
            value: 0.0,
            allowed: "a support with a coarser copy".into(),
        })
    }

    /// Solves the current time step at journal state `state`: force and moments the journal
    /// puts on the support (`force_n`, `moment_nm`) and their derivatives in `sensitivities`
    /// (with the tilt columns). A failed trial leaves the support at its last accepted step.
    fn respond(&mut self, state: &JournalState) -> Result<FilmSolution, FilmError>;

    /// The full outputs (friction, flows) of the last [`JournalSupport::respond`], whose
    /// solution `solution` is: `respond` may leave them out, as trial states are thrown away.
    fn complete(&mut self, solution: FilmSolution) -> Result<FilmSolution, FilmError> {
        Ok(solution)
    }

    /// Accepts the last [`JournalSupport::respond`] as the new old time level.
    fn accept(&mut self);

    /// Sets the length of the following time steps, s.
    fn set_time_step(&mut self, dt_s: f64) -> Result<(), FilmError>;

    /// Saves the old time levels.
    fn checkpoint(&self) -> Self::Checkpoint;

    /// Returns to a [`JournalSupport::checkpoint`].
    fn restore(&mut self, checkpoint: &Self::Checkpoint);

    /// The nearest state the support can take (for a rough film: the journal surface at most
    /// 2σ into the shell at both edges, plus 1.5× the largest elastic opening of the last
    /// solve when the shell is elastic).
    fn admissible(&self, state: JournalState) -> JournalState;

    /// Radial clearance (m) and width (m): the scales of periodicity and moment residuals.
    fn clearance_and_width_m(&self) -> (f64, f64);

    /// Ends the time steps.
    fn finish(&mut self) {}

    /// The support's own unknowns at the last accepted step, for a later step's predictor
    /// ([`Self::expect_step_change`]); `None` (the default) when it has none.
    fn accepted_level(&self) -> Option<Vec<f64>> {
        None
    }

    /// The change of the support's own unknowns (`du`, the difference of two
    /// [`Self::accepted_level`]s) and of the journal state (`ds`, [Δe_x, Δe_y, Δγ_x, Δγ_y])
    /// the next step is expected to make, for its predictor. The default ignores it.
    fn expect_step_change(&mut self, _du: Vec<f64>, _ds: [f64; 4]) {}

    /// Bordered steps (optional; [`FilmLinearization`]): starts the current step's iterations
    /// at `state`. Returns whether the support takes them (the default does not: the train
    /// then calls [`Self::respond`] at every trial). Then, per iteration,
    /// [`Self::bordered_evaluate`], and where the iterate is to move [`Self::bordered_linearize`]
    /// and [`Self::bordered_advance`]; at the end
    /// [`Self::bordered_finish`] (followed by [`Self::accept`]) or [`Self::bordered_abandon`].
    fn bordered_begin(&mut self, _state: &JournalState) -> bool {
        false
    }

    /// The support's residual and load at the current iterate (`load_change` zero).
    fn bordered_evaluate(&mut self) -> Result<FilmLinearization, FilmError> {
        Err(no_bordered_steps())
    }

    /// After [`Self::bordered_evaluate`] gave `lin`: the support's own unknowns' update,
    /// solved for a residual tolerance `tolerance` (relative), and its load change into
    /// `lin.load_change`.
    fn bordered_linearize(
        &mut self,
        _lin: &mut FilmLinearization,
        _tolerance: f64,
    ) -> Result<(), FilmError> {
        Err(no_bordered_steps())
    }

    /// After [`Self::bordered_linearize`]: d(load)/d[e_x, e_y, γ_x, γ_y] of the support with
    /// its own unknowns following the state on their linearization (needed before a
    /// [`Self::bordered_advance`] that moves the state).
    fn bordered_stiffness(&mut self) -> Result<[[f64; 4]; 4], FilmError> {
        Err(no_bordered_steps())
    }

    /// [`Self::bordered_linearize`] then [`Self::bordered_stiffness`], as one call so that a
    /// support may overlap the two (the same numbers).
    fn bordered_linearize_and_stiffness(
        &mut self,
        lin: &mut FilmLinearization,
        tolerance: f64,
    ) -> Result<[[f64; 4]; 4], FilmError> {
        self.bordered_linearize(lin, tolerance)?;
        self.bordered_stiffness()
    }

    /// Moves the support's own unknowns by `lambda` of their update plus their response to
    /// the state change `ds` ([Δe_x, Δe_y, Δγ_x, Δγ_y]), to the journal state `state`.
    fn bordered_advance(
        &mut self,
        _lambda: f64,
        _ds: [f64; 4],
        _state: &JournalState,
    ) -> Result<(), FilmError> {
        Err(no_bordered_steps())
    }

    /// The solution at the converged iterate (`state`, last linearized as `lin`).
    fn bordered_finish(
        &mut self,
        _state: &JournalState,
        _lin: &FilmLinearization,
        _iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        Err(no_bordered_steps())
    }

    /// [`Self::bordered_finish`], where the caller either passes the solution to
    /// [`Self::complete`] or discards it: a support may leave out the outputs that `complete`
    /// computes anew (by default the full solution).
    fn bordered_finish_bare(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        self.bordered_finish(state, lin, iterations)
    }

    /// Abandons the bordered iterations: back to the last accepted step.
    fn bordered_abandon(&mut self) {}
}

fn no_bordered_steps() -> FilmError {
    FilmError::InvalidInput {
        field: "support",
        value: 0.0,
        allowed: "a support that takes bordered steps".into(),
    }
}

impl JournalSupport for FilmSolver {
    type Checkpoint = Option<TransientCheckpoint>;

    fn rest_position(&mut self, load_n: [f64; 2]) -> JournalState {
        let scale = load_n[0].hypot(load_n[1]);
        if scale < 1e-3 {
            return JournalState::at(0.0, 0.0);
        }
        solve_equilibrium(
            self,
            LoadTarget { force_n: load_n },
            None,
            EquilibriumSettings::default(),
        )
        .map(|eq| eq.state)
        .unwrap_or_else(|_| JournalState::at(0.0, 0.0))
    }

    fn start(&mut self, state: &JournalState, dt_s: f64) -> Result<(), FilmError> {
        train_settings(self);
        self.solve(&self.admissible(*state))?;
        self.begin_transient(dt_s)
    }

    fn half_grid_copy(&self) -> Option<Self> {
        FilmSolver::half_grid_copy(self)
    }

    fn start_from(&mut self, coarse: &Self, dt_s: f64) -> Result<(), FilmError> {
        train_settings(self);
        self.begin_transient_from(coarse, dt_s)
    }

    fn respond(&mut self, state: &JournalState) -> Result<FilmSolution, FilmError> {
        match self.solve(state) {
            Ok(s) => Ok(s),
            Err(e) => {
                // Back to the last accepted step's film as the warm start.
                self.reset();
                Err(e)
            }
        }
    }

    fn complete(&mut self, solution: FilmSolution) -> Result<FilmSolution, FilmError> {
        self.complete_outputs(solution)
    }

    fn accept(&mut self) {
        self.accept_step();
    }

    fn set_time_step(&mut self, dt_s: f64) -> Result<(), FilmError> {
        FilmSolver::set_time_step(self, dt_s)
    }

    fn checkpoint(&self) -> Self::Checkpoint {
        self.transient_checkpoint()
    }

    fn restore(&mut self, checkpoint: &Self::Checkpoint) {
        if let Some(cp) = checkpoint {
            self.restore_transient(cp);
        }
    }

    fn admissible(&self, state: JournalState) -> JournalState {
        let p = self.problem();
        let sigma = p.roughness.sigma_m();
        let c = p.geometry.clearance_m;
        // As the film's own position Newton: rough films up to 2σ into the asperities, smooth
        // ones inside ε = 0.99.
        let e_max = if sigma > 0.0 {
            c + 2.0 * sigma
        } else {
            crate::film::SMOOTH_EPS_MAX * c
        };
        // An elastic shell recedes under the film: the journal may follow it (by up to 1.5×
        // the largest opening of the last solve, which the next solve then updates).
        let e_max = e_max + 1.5 * self.elastic_opening_m();
        let half = 0.5 * p.geometry.length_m;
        let relief = p.geometry.edge_relief;
        if !relief.is_active() {
            return within_clearance(state, e_max, half);
        }
        // An edge relief opens the bore towards the edges: the limit holds where the relief
        // starts, and at the edges it is the relief's depth further out.
        let s = within_clearance(state, e_max + relief.depth_m, half);
        within_clearance(s, e_max, half - relief.width_m)
    }

    fn clearance_and_width_m(&self) -> (f64, f64) {
        let g = &self.problem().geometry;
        (g.clearance_m, g.length_m)
    }

    fn bordered_begin(&mut self, state: &JournalState) -> bool {
        self.coupled_step_begin(state).is_ok()
    }

    fn bordered_evaluate(&mut self) -> Result<FilmLinearization, FilmError> {
        self.coupled_step_evaluate()
    }

    fn bordered_linearize(
        &mut self,
        lin: &mut FilmLinearization,
        tolerance: f64,
    ) -> Result<(), FilmError> {
        self.coupled_step_linearize(lin, tolerance)
    }

    fn bordered_stiffness(&mut self) -> Result<[[f64; 4]; 4], FilmError> {
        self.coupled_step_responses()
    }

    fn bordered_linearize_and_stiffness(
        &mut self,
        lin: &mut FilmLinearization,
        tolerance: f64,
    ) -> Result<[[f64; 4]; 4], FilmError> {
        self.coupled_step_linearize_and_respond(lin, tolerance)
    }

    fn bordered_advance(
        &mut self,
        lambda: f64,
        ds: [f64; 4],
        state: &JournalState,
    ) -> Result<(), FilmError> {
        self.coupled_step_advance(lambda, ds, state)
    }

    fn bordered_finish(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        self.coupled_step_finish(state, lin, iterations)
    }

    fn bordered_finish_bare(
        &mut self,
        state: &JournalState,
        lin: &FilmLinearization,
        iterations: usize,
    ) -> Result<FilmSolution, FilmError> {
        self.coupled_step_finish_bare(state, lin, iterations)
    }

    fn bordered_abandon(&mut self) {
        self.coupled_step_abandon();
    }

    fn accepted_level(&self) -> Option<Vec<f64>> {
        self.accepted_film().map(<[f64]>::to_vec)
    }

    fn expect_step_change(&mut self, du: Vec<f64>, ds: [f64; 4]) {
        FilmSolver::expect_step_change(self, du, ds);
    }

    fn finish(&mut self) {
        self.end_transient();
        let mut s = self.settings();
        s.friction_and_flows = true;
        s.keep_fields = true;
        self.set_settings(s);
    }
}

/// The film settings of a train's time steps.
fn train_settings(film: &mut FilmSolver) {
    // Chord sensitivities (from the film's last LU): the train's Newton iteration stops on
    // its force residual, so they change only its path. Measured at 1900 rpm on an idle
    // machine: 10–16 % less time per run than exact ones, the same films to 1 nm.
    let mut s = film.settings();
    s.sensitivities = SensitivityMode::Approximate;
    s.tilt_sensitivities = true;
    // The bordered step's limits on a stale LU: 12 × 120 at 4°, 1900 rpm, 52 → 39 s CPU
    // per run, the same films to 1e-5.
    s.strict_lu_reuse_in_transients = true;
    // Friction and flows only for the accepted state ([`JournalSupport::complete`]):
    // 8 % of a coupled run went to those of trial states (perf, session 16).
    s.friction_and_flows = false;
    // Nor the fields: the train records scalars only (as the single-bearing cycle).
    s.keep_fields = false;
    film.set_settings(s);
}

/// Moves a state into the disc |e| ≤ `e_max` at both edges z = ±`half` (hence everywhere
/// between): each edge centre that lies outside is pulled radially onto the circle, and the
/// mid-plane position and tilt follow from the two edges — as when a tilted journal's edge
/// meets the shell.
pub(crate) fn within_clearance(s: JournalState, e_max: f64, half: f64) -> JournalState {
    let edge = |sign: f64| {
        (
            s.ex_m + sign * half * s.tilt_x,
            s.ey_m + sign * half * s.tilt_y,
        )
    };
    let (p, m) = (edge(1.0), edge(-1.0));
    let inside = |(x, y): (f64, f64)| x.hypot(y) <= e_max;
    if inside(p) && inside(m) {
        return s;
    }
    let pull = |(x, y): (f64, f64)| {
        let r = x.hypot(y);
        if r > e_max {
            (x * e_max / r, y * e_max / r)
        } else {
            (x, y)
        }
    };
    let (p, m) = (pull(p), pull(m));
    if half == 0.0 {
        return JournalState {
            ex_m: p.0,
            ey_m: p.1,
            ..s
        };
    }
    JournalState {
        ex_m: 0.5 * (p.0 + m.0),
        ey_m: 0.5 * (p.1 + m.1),
        tilt_x: (p.0 - m.0) / (2.0 * half),
        tilt_y: (p.1 - m.1) / (2.0 * half),
    }
}

/// A linear elastic support: force k·e, moment k_t·γ (no damping, no film). For limit checks
/// of the crank train (rigid-support and hinged-shaft limits), not for bearings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSupport {
    /// Translational stiffness k, N/m (> 0).
    pub stiffness_n_m: f64,
    /// Tilt stiffness k_t, N·m per unit tilt (≥ 0; 0: no moment carried).
    pub tilt_stiffness_nm: f64,
    /// Nominal clearance, m: h_min is reported as c − |e| and states are kept within c.
    pub clearance_m: f64,
    /// Nominal width, m (the scale of moment residuals).
    pub width_m: f64,
}

impl JournalSupport for LinearSupport {
    type Checkpoint = ();

    fn rest_position(&mut self, load_n: [f64; 2]) -> JournalState {
        JournalState::at(
            load_n[0] / self.stiffness_n_m,
            load_n[1] / self.stiffness_n_m,
        )
    }

    fn start(&mut self, _state: &JournalState, _dt_s: f64) -> Result<(), FilmError> {
        Ok(())
    }

    fn respond(&mut self, s: &JournalState) -> Result<FilmSolution, FilmError> {
        let (k, kt) = (self.stiffness_n_m, self.tilt_stiffness_nm);
        let mut jacobian = [[0.0; 4]; 4];
        jacobian[0][0] = k;
        jacobian[1][1] = k;
        jacobian[2][2] = kt;
        jacobian[3][3] = kt;
        Ok(FilmSolution {
            force_n: [k * s.ex_m, k * s.ey_m],
            moment_nm: [kt * s.tilt_x, kt * s.tilt_y],
            h_min_m: self.clearance_m - s.ex_m.hypot(s.ey_m),
            sensitivities: Some(Sensitivities { jacobian }),
            ..Default::default()
        })
    }

    fn accept(&mut self) {}

    fn set_time_step(&mut self, _dt_s: f64) -> Result<(), FilmError> {
        Ok(())
    }

    fn checkpoint(&self) -> Self::Checkpoint {}

    fn restore(&mut self, _checkpoint: &Self::Checkpoint) {}

    fn admissible(&self, state: JournalState) -> JournalState {
        state
    }

    fn clearance_and_width_m(&self) -> (f64, f64) {
        (self.clearance_m, self.width_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With an edge relief a journal's edge may go as far out as the relief is deep, but not
    /// the journal where the relief starts.
    #[test]
    fn a_relieved_bore_admits_its_depth_at_the_edges() {
        use crate::film::{EdgeRelief, FilmProblem, FilmSettings, Grid};
        let mut p = FilmProblem::representative_main_bearing(Grid {
            n_axial: 8,
            n_circ: 64,
        });
        p.geometry.edge_relief = EdgeRelief {
            depth_m: 10e-6,
            width_m: 3e-3,
        };
        let (c, sigma) = (p.geometry.clearance_m, p.roughness.sigma_m());
        let film = FilmSolver::with_problem(p, FilmSettings::default()).unwrap();
        let e_max = c + 2.0 * sigma;
        let (half, z0) = (0.02, 0.017);
        // The mid-plane at e_max − 20 µm, tilted so that the edge z = +L/2 is 21 µm further
        // out: past e_max, inside e_max + depth, and the relief's start (17.85 µm further out)
        // inside e_max. Kept as it is.
        let tilted = |edge_out: f64| JournalState {
            ex_m: 0.0,
            ey_m: -(e_max - 20e-6),
            tilt_x: 0.0,
            tilt_y: -edge_out / half,
        };
        let s = tilted(21e-6);
        assert!(s.ey_m.abs() + half * s.tilt_y.abs() > e_max);
        assert_eq!(film.admissible(s), s);
        // Further out, the relief's start would pass e_max: pulled back onto it.
        let a = film.admissible(tilted(30e-6));
        for sign in [1.0, -1.0] {
            let e = (a.ex_m + sign * z0 * a.tilt_x).hypot(a.ey_m + sign * z0 * a.tilt_y);
            assert!(e <= e_max * (1.0 + 1e-12), "relief start at {e}");
        }
    }

    #[test]
    fn clamped_states_stay_inside_at_both_edges() {
        // Tilts in many directions: both edges end within e_max (round-off), an edge that was
        // inside does not move, and admissible states are kept bit for bit.
        let (e_max, half) = (60e-6, 0.02);
        for k in 0..40 {
            let a = k as f64 * 0.7;
            let s = JournalState {
                ex_m: 50e-6 * a.cos(),
                ey_m: 50e-6 * a.sin(),
                tilt_x: 2e-3 * (1.3 * a).cos(),
                tilt_y: 2e-3 * (0.4 * a).sin(),
            };
            let c = within_clearance(s, e_max, half);
            for sign in [1.0, -1.0] {
                let e = (c.ex_m + sign * half * c.tilt_x).hypot(c.ey_m + sign * half * c.tilt_y);
                assert!(e <= e_max * (1.0 + 1e-12), "edge at {e}");
                // An edge inside stays where it was.
                let (x, y) = (
                    s.ex_m + sign * half * s.tilt_x,
                    s.ey_m + sign * half * s.tilt_y,
                );
                if x.hypot(y) <= e_max {
                    let (xc, yc) = (
                        c.ex_m + sign * half * c.tilt_x,
                        c.ey_m + sign * half * c.tilt_y,
                    );
                    assert!((x - xc).abs() < 1e-18 && (y - yc).abs() < 1e-18);
                }
            }
        }
        let inside = JournalState {
            ex_m: 10e-6,
            ey_m: -5e-6,
            tilt_x: 1e-4,
            tilt_y: 0.0,
        };
        assert_eq!(within_clearance(inside, e_max, half), inside);
    }
}
