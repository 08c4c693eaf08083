//! What one film solve returns (SI, bearing frame).

/// Derivatives of the total film force (hydrodynamic + asperity) and moments with respect to
/// the journal state `[e_x, e_y, γ_x, γ_y]`, from the converged factorization.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sensitivities {
    /// `d[Fx, Fy, Mx, My] / d[ex, ey, γx, γy]`: row = output, column = state component.
    /// Units: N/m for force/position, N (per m/m) for force/tilt, N for moment/position,
    /// N·m for moment/tilt.
    pub jacobian: [[f64; 4]; 4],
}

/// Result of one film solve.
#[derive(Clone, Debug, Default)]
pub struct FilmSolution {
    /// Hydrodynamic (oil-film) force the journal puts on the film, [Fx, Fy], N.
    pub hydro_force_n: [f64; 2],
    /// Asperity contact force (Greenwood–Tripp), [Fx, Fy], N.
    pub asperity_force_n: [f64; 2],
    /// Total force, hydrodynamic + asperity, N.
    pub force_n: [f64; 2],
    /// Total moment about the mid-plane, [Mx, My] = ∬ z·(dFx, dFy), N·m.
    pub moment_nm: [f64; 2],
    /// Friction torque on the journal from viscous shear (shear on the oil fraction θ in
    /// cavitated cells), N·m.
    pub hydraulic_torque_nm: f64,
    /// Viscous friction torque with the full film's Couette shear over the whole circumference
    /// (the classic design-chart convention), N·m.
    pub hydraulic_torque_full_film_nm: f64,
    /// Asperity (boundary) friction torque, μ_b·p_a, N·m.
    pub asperity_torque_nm: f64,
    /// Hydraulic friction power, W.
    pub hydraulic_power_w: f64,
    /// Asperity friction power, W.
    pub asperity_power_w: f64,
    /// Minimum nominal film thickness over the bearing surface, m: over the cell centres and
    /// the bearing edges (a tilted journal's film is thinnest at an edge, half a cell beyond
    /// the edge cells), refined between columns in θ by the parabola through three (the
    /// shell's deformation taken as its cell's).
    pub h_min_m: f64,
    /// Angle θ of the minimum film (bearing frame), rad.
    pub h_min_theta_rad: f64,
    /// Axial position of the minimum film, m (± half the width at an edge).
    pub h_min_z_m: f64,
    /// Peak oil-film pressure (gauge above cavitation), Pa.
    pub p_max_pa: f64,
    /// Peak asperity contact pressure, Pa.
    pub p_asperity_max_pa: f64,
    /// Share of the film area where asperities touch (h/σ < 4, paper eq. 22), with the gap
    /// taken linear across each half of a cell's width.
    pub contact_ratio: f64,
    /// Net oil flow delivered by the supply features, m³/s.
    pub supply_flow_m3_s: f64,
    /// Oil flow leaving through both bearing edges, m³/s.
    pub edge_flow_m3_s: f64,
    /// Oil volume stored in the film outside the feed cells, Σ θ·h_T·dA, m³.
    pub stored_volume_m3: f64,
    /// Rate of change of the stored volume over the last time step (0 when steady), m³/s.
    /// Mass balance of a step: supply − edge − storage rate = 0.
    pub storage_rate_m3_s: f64,
    /// Flow entering the film at the downstream side of the feed (the design charts' Q), m³/s.
    pub feed_inflow_m3_s: f64,
    /// Share of the film area that is cavitated (θ < 1).
    pub cavitated_fraction: f64,
    /// Newton iterations of this solve.
    pub iterations: usize,
    /// Numeric sparse LU factorizations of this solve (Newton steps and sensitivities).
    pub factorizations: usize,
    /// BiCGSTAB iterations on a reused LU of this solve.
    pub krylov_iterations: usize,
    /// Final scaled residual (max-norm).
    pub residual: f64,
    /// Force and moment sensitivities, when requested.
    pub sensitivities: Option<Sensitivities>,
    /// Pressure field, Pa, cell `j·n_axial + k` (film-solve frame; see `frame_rotation_rad`).
    pub pressure_pa: Vec<f64>,
    /// Fill fraction θ per cell.
    pub fill: Vec<f64>,
    /// Nominal film thickness per cell, m.
    pub film_m: Vec<f64>,
    /// Rotation of the frame of the fields relative to the bearing frame, rad (non-zero only
    /// when the feed follows the journal: the fields are then in the line-of-centres frame).
    pub frame_rotation_rad: f64,
}
