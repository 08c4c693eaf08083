//! The crankshaft beam model and its Craig–Bampton reduction against independent solutions:
//! Clapeyron's three-moment equation, the Timoshenko cantilever, the exact Timoshenko
//! simply-supported frequencies, the lever rule for hinged journals, and the full model for
//! the reduction. Each tolerance says why.

use lubeopt::crankshaft::*;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// A prismatic segment.
fn seg(l: f64, ei: f64, kga: f64, rho_a: f64, rho_i: f64) -> BeamSegment {
    BeamSegment {
        length_m: l,
        bending_stiffness_nm2: ei,
        shear_stiffness_n: kga,
        mass_per_length_kg_m: rho_a,
        rotary_inertia_kg_m: rho_i,
    }
}

/// A uniform beam over supports at `z`, one segment per span, pins at `pin_frac` of each span.
fn uniform_beam(z: &[f64], pin_frac: &[f64], ei: f64, kga: f64) -> CrankshaftBeam {
    CrankshaftBeam {
        journal_z_m: z.to_vec(),
        throws: (0..z.len() - 1)
            .map(|k| ThrowSpan {
                pin_z_m: z[k] + pin_frac[k] * (z[k + 1] - z[k]),
                segments: vec![seg(z[k + 1] - z[k], ei, kga, 60.0, 0.05)],
            })
            .collect(),
    }
}

/// Clapeyron's three-moment equation for a continuous Euler–Bernoulli beam of constant EI on
/// simple supports, point loads `p[s]` at distance `a[s]` from the left support of span s, end
/// moments zero. Support moments (sagging positive) from the tridiagonal system
///   M_{i−1}L_l + 2M_i(L_l + L_r) + M_{i+1}L_r = −P_l a_l(L_l² − a_l²)/L_l − P_r b_r(L_r² − b_r²)/L_r
/// (l, r the spans left and right of support i, b = L − a), then each span's reactions from its
/// statics: R_left = P b/L + (M_right − M_left)/L, R_right = P a/L − (M_right − M_left)/L.
/// Returns the reaction at each support in the direction of the loads.
fn three_moment_reactions(len: &[f64], a: &[f64], p: &[f64]) -> Vec<f64> {
    let ns = len.len();
    let n = ns - 1; // interior supports 1..=n
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for r in 0..n {
        let (l, rr) = (r, r + 1); // spans left and right of support r + 1
        let (ll, lr) = (len[l], len[rr]);
        sub[r] = ll;
        diag[r] = 2.0 * (ll + lr);
        sup[r] = lr;
        let al = a[l];
        let br = len[rr] - a[rr];
        rhs[r] = -p[l] * al * (ll * ll - al * al) / ll - p[rr] * br * (lr * lr - br * br) / lr;
    }
    // Thomas algorithm.
    for r in 1..n {
        let w = sub[r] / diag[r - 1];
        diag[r] -= w * sup[r - 1];
        rhs[r] -= w * rhs[r - 1];
    }
    let mut m_int = vec![0.0; n];
    for r in (0..n).rev() {
        let next = if r + 1 < n { m_int[r + 1] } else { 0.0 };
        m_int[r] = (rhs[r] - sup[r] * next) / diag[r];
    }
    let mut m = vec![0.0; ns + 1];
    m[1..=n].copy_from_slice(&m_int);
    let mut reac = vec![0.0; ns + 1];
    for s in 0..ns {
        let (l, aa) = (len[s], a[s]);
        let b = l - aa;
        let dm = (m[s + 1] - m[s]) / l;
        reac[s] += p[s] * b / l + dm;
        reac[s + 1] += p[s] * aa / l - dm;
    }
    reac
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn three_moment_equation_checks_the_continuous_beam() {
    // Euler–Bernoulli (κGA = ∞) so the three-moment equation is the exact answer; the FE
    // element is exact for nodal loads, so agreement is to round-off of a ~100-DOF Cholesky
    // solve with entries up to 12EI/L³ (asserted 1e-9 of the load; brief asks ~1e-6).
    let ei = 2.0e6;
    // (support positions, pin position as a fraction of each span, pin forces)
    type Case = (Vec<f64>, Vec<f64>, Vec<[f64; 2]>);
    let cases: Vec<Case> = vec![
        // Equal spans, one load mid-span in span 3 (y).
        (
            (0..7).map(|j| 0.152 * j as f64).collect(),
            vec![0.5; 6],
            (0..6)
                .map(|k| if k == 2 { [0.0, -1.0e5] } else { [0.0; 2] })
                .collect(),
        ),
        // Equal spans, one load off-centre (a = 0.3 L) in span 2 (x).
        (
            (0..7).map(|j| 0.152 * j as f64).collect(),
            vec![0.5, 0.3, 0.5, 0.5, 0.5, 0.5],
            (0..6)
                .map(|k| if k == 1 { [7.5e4, 0.0] } else { [0.0; 2] })
                .collect(),
        ),
        // Unequal spans, off-centre pins, loads in every span and both planes.
        (
            vec![0.0, 0.15, 0.31, 0.45, 0.602, 0.772, 0.922],
            vec![0.5, 0.3, 0.62, 0.45, 0.71, 0.2],
            (0..6)
                .map(|k| [1e4 * (k as f64 - 2.5), -3e4 + 1.1e4 * k as f64])
                .collect(),
        ),
    ];
    for (z, frac, f) in cases {
        let beam = uniform_beam(&z, &frac, ei, f64::INFINITY);
        let model = CrankshaftModel::new(&beam, &BeamModelOptions::default()).unwrap();
        let sol = model.static_rigid_supports(&f).unwrap();
        let len: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let a: Vec<f64> = (0..6).map(|k| frac[k] * len[k]).collect();
        let scale = max_abs(f.iter().flat_map(|x| x.iter().copied()));
        for c in 0..2 {
            let p: Vec<f64> = f.iter().map(|x| x[c]).collect();
            let reference = three_moment_reactions(&len, &a, &p);
            let err = max_abs((0..7).map(|j| sol.bearing_loads[j][c] - reference[j]));
            eprintln!(
                "three-moment: plane {c}, max error / max load = {:.2e}",
                err / scale
            );
            assert!(err <= 1e-9 * scale, "plane {c}: error {err}");
        }
    }
}

#[test]
fn two_span_textbook_values() {
    // Independent of the helper above: two equal spans, P mid-span in span 1 →
    // reactions 13/32, 22/32, −3/32 of P (standard beam tables). Round-off only.
    let beam = uniform_beam(&[0.0, 1.0, 2.0], &[0.5, 0.5], 1e5, f64::INFINITY);
    let model = CrankshaftModel::new(&beam, &BeamModelOptions::default()).unwrap();
    let sol = model
        .static_rigid_supports(&[[0.0, 32.0], [0.0, 0.0]])
        .unwrap();
    let got: Vec<f64> = sol.bearing_loads.iter().map(|l| l[1]).collect();
    for (g, e) in got.iter().zip([13.0, 22.0, -3.0]) {
        assert!((g - e).abs() < 1e-10, "{got:?}");
    }
}

#[test]
fn timoshenko_cantilever_tip_deflection() {
    // Tip load P on a clamped prismatic beam: w = PL³/3EI + PL/κGA (Timoshenko). A thick beam
    // (Φ = 12EI/κGA L² ≈ 0.6) so that the shear term is 17 % of the answer. The interdependent
    // element is exact for this, with one element or many (round-off, 1e-10 relative).
    let (ei, kga, l, p): (f64, f64, f64, f64) = (1.8e6, 2.0e8, 0.4, 1.0e4);
    let w_ref = p * l.powi(3) / (3.0 * ei) + p * l / kga;
    // One element.
    let k = timoshenko_stiffness(ei, kga, l);
    let det = k[2][2] * k[3][3] - k[2][3] * k[3][2];
    let w1 = k[3][3] * p / det;
    eprintln!(
        "cantilever, 1 element: rel. error {:.2e}",
        (w1 - w_ref).abs() / w_ref
    );
    assert!((w1 - w_ref).abs() < 1e-10 * w_ref);
    // Many elements through the assembled model: three segments, a pin node, 7 elements each;
    // clamp all four DOFs of journal 0 and load journal 1 in both planes.
    let beam = CrankshaftBeam {
        journal_z_m: vec![0.0, l],
        throws: vec![ThrowSpan {
            pin_z_m: 0.45 * l,
            segments: vec![
                seg(0.3 * l, ei, kga, 50.0, 0.1),
                seg(0.5 * l, ei, kga, 50.0, 0.1),
                seg(0.2 * l, ei, kga, 50.0, 0.1),
            ],
        }],
    };
    let opts = BeamModelOptions {
        elements_per_segment: 7,
        ..Default::default()
    };
    let model = CrankshaftModel::new(&beam, &opts).unwrap();
    let lay = &model.layout;
    assert_eq!(lay.nodes.len(), 1 + 4 * 7);
    let clamp = lay.dofs[lay.journal_node(0)].indices();
    let free: Vec<usize> = (0..model.n_dofs()).filter(|d| !clamp.contains(d)).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |i, j| model.k[(free[i], free[j])]);
    let tip = lay.dofs[lay.journal_node(1)];
    let mut f = DVector::zeros(free.len());
    let pos = |d: usize| free.iter().position(|&x| x == d).unwrap();
    f[pos(tip.ux)] = p;
    f[pos(tip.uy)] = -0.5 * p;
    let u = kff.cholesky().unwrap().solve(&f);
    let (wx, wy) = (u[pos(tip.ux)], u[pos(tip.uy)]);
    eprintln!(
        "cantilever, 28 elements: rel. errors {:.2e}, {:.2e}",
        (wx - w_ref).abs() / w_ref,
        (wy + 0.5 * w_ref).abs() / (0.5 * w_ref)
    );
    assert!((wx - w_ref).abs() < 1e-10 * w_ref);
    assert!((wy + 0.5 * w_ref).abs() < 1e-10 * w_ref);
    // Section tilt at the tip: PL²/2EI, unaffected by shear.
    let t_ref = p * l * l / (2.0 * ei);
    assert!((u[pos(tip.tilt_left[0])] - t_ref).abs() < 1e-10 * t_ref);
}

#[test]
fn simply_supported_frequencies_match_exact_timoshenko() {
    // Exact Timoshenko SS beam (w = W sin kz, ψ = Ψ cos kz, k = nπ/L):
    //   (κGA k² − ω²ρA)(EI k² + κGA − ω²ρI) − (κGA k)² = 0, lower root = bending branch.
    // Tests the consistent mass with rotary inertia and shear. Thick beam (L/D ≈ 4.3, the
    // exact Timoshenko value is 6 % below Euler–Bernoulli). The consistent-mass model is a
    // Ritz method, so it converges from above; the element's shear strain is constant, so the
    // error falls as h² (measured ratio ≈ 4 per halving; Euler–Bernoulli elements give h⁴).
    // With 40 elements: mode 1 within 1e-5, modes 2–3 within 5e-4 (measured 5.4e-6, 6.4e-5,
    // 2.3e-4); each frequency appears in both planes.
    let (l, d) = (0.5, 0.115);
    let s = BeamSegment::solid_circular(&Material::default(), d, l);
    let beam = CrankshaftBeam {
        journal_z_m: vec![0.0, l],
        throws: vec![ThrowSpan {
            pin_z_m: 0.5 * l,
            segments: vec![s],
        }],
    };
    let (ei, kga, ra, ri) = (
        s.bending_stiffness_nm2,
        s.shear_stiffness_n,
        s.mass_per_length_kg_m,
        s.rotary_inertia_kg_m,
    );
    let exact = |n: usize| {
        let k = n as f64 * PI / l;
        let a = ra * ri;
        let b = -(ra * (ei * k * k + kga) + ri * kga * k * k);
        let c = kga * ei * k.powi(4);
        ((-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).sqrt() / (2.0 * PI)
    };
    let mut errs = Vec::new();
    for n_el in [20, 40] {
        let opts = BeamModelOptions {
            elements_per_segment: n_el,
            ..Default::default()
        };
        let model = CrankshaftModel::new(&beam, &opts).unwrap();
        let fe = model.natural_frequencies_hz(Supports::Rigid).unwrap();
        let mut worst = 0.0f64; // mode 1's error, for the convergence rate
        for n in 1..=3 {
            let ex = exact(n);
            let eb = (ei / ra).sqrt() * (n as f64 * PI / l).powi(2) / (2.0 * PI);
            for f in [fe[2 * n - 2], fe[2 * n - 1]] {
                let rel = (f - ex) / ex;
                eprintln!(
                    "SS {n_el} el., mode {n}: FE {f:.3} Hz, exact {ex:.3} Hz (EB {eb:.1}), rel {rel:.2e}"
                );
                assert!(rel > -1e-9, "below the exact value: mode {n}: {f} vs {ex}");
                if n == 1 {
                    worst = worst.max(rel);
                }
                if n_el == 40 {
                    assert!(rel < if n == 1 { 1e-5 } else { 5e-4 }, "mode {n}: {rel}");
                }
            }
        }
        errs.push(worst);
    }
    let ratio = errs[0] / errs[1];
    assert!((3.5..4.5).contains(&ratio), "convergence ratio {ratio}");
}

#[test]
fn hinged_journals_reproduce_the_lever_rule() {
    // Hinges at every journal make each span simply supported: the bearing loads are the
    // lever-rule split exactly (round-off, 1e-9 of the load). Default crankshaft, mid-span and
    // moved pins, unequal spacing via a custom beam.
    let mut beams = vec![CrankshaftBeam::default()];
    let mut moved = CrankshaftBeam::default();
    for (k, t) in moved.throws.iter_mut().enumerate() {
        t.pin_z_m += 0.01 * (k as f64 - 2.5);
    }
    beams.push(moved);
    beams.push(uniform_beam(
        &[0.0, 0.15, 0.31, 0.45, 0.602, 0.772, 0.922],
        &[0.5, 0.3, 0.62, 0.45, 0.71, 0.2],
        1e6,
        3e8,
    ));
    let f: Vec<[f64; 2]> = (0..6)
        .map(|k| [2e4 * (k as f64 - 2.0), -1.5e5 + 3e4 * k as f64])
        .collect();
    let scale = max_abs(f.iter().flat_map(|x| x.iter().copied()));
    for beam in &beams {
        let opts = BeamModelOptions {
            hinged_at_journals: true,
            elements_per_segment: 2,
        };
        let model = CrankshaftModel::new(beam, &opts).unwrap();
        let sol = model.static_rigid_supports(&f).unwrap();
        let lever = lever_rule_loads(beam, &f).unwrap();
        let err = max_abs(
            (0..7)
                .flat_map(|j| (0..2).map(move |c| (j, c)))
                .map(|(j, c)| sol.bearing_loads[j][c] - lever[j][c]),
        );
        eprintln!(
            "hinged vs lever rule: max error / max load = {:.2e}",
            err / scale
        );
        assert!(err <= 1e-9 * scale);
    }
}

#[test]
fn continuous_beam_is_in_equilibrium_and_differs_from_the_lever_rule() {
    // Σ loads = Σ forces and Σ z·loads = Σ z_pin·forces (statics, round-off); the continuous
    // beam is statically indeterminate, so it must differ from the lever rule.
    let beam = CrankshaftBeam::default();
    let model = CrankshaftModel::new(&beam, &BeamModelOptions::default()).unwrap();
    let mut f = vec![[0.0; 2]; 6];
    f[5] = [0.0, -2.0e5]; // firing load on throw 6 only
    let sol = model.static_rigid_supports(&f).unwrap();
    let lever = lever_rule_loads(&beam, &f).unwrap();
    let sum: f64 = sol.bearing_loads.iter().map(|l| l[1]).sum();
    let mom: f64 = (0..7)
        .map(|j| beam.journal_z_m[j] * sol.bearing_loads[j][1])
        .sum();
    assert!((sum + 2.0e5).abs() < 1e-6);
    assert!((mom + 2.0e5 * beam.throws[5].pin_z_m).abs() < 1e-6);
    eprintln!(
        "throw 6 load on the default crankshaft, continuous: MB5 {:.0} N, MB6 {:.0} N, MB7 {:.0} N \
         (lever rule {:.0}, {:.0}, {:.0})",
        sol.bearing_loads[4][1],
        sol.bearing_loads[5][1],
        sol.bearing_loads[6][1],
        lever[4][1],
        lever[5][1],
        lever[6][1]
    );
    // The continuous beam moves load from the end bearing MB7 to MB6 and puts an uplift on MB5.
    assert!(sol.bearing_loads[6][1] > lever[6][1] && sol.bearing_loads[5][1] < lever[5][1]);
    assert!(sol.bearing_loads[4][1] > 0.0);
}

fn pin_forces() -> Vec<[f64; 2]> {
    (0..6)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 3.0;
            [-5e4 * a.sin() + 1e4, -1.2e5 * (1.0 + 0.5 * a.cos())]
        })
        .collect()
}

#[test]
fn craig_bampton_statics_match_the_full_model() {
    // Reactions: exact for any n_modes (static condensation is exact at the boundary and the
    // pin loads reach it through Ψᵀf_i) — asserted to 1e-9 of the load (round-off of two
    // different factorizations). Pin deflection: Tq alone converges with the modes, slowly —
    // the stubby, shear-dominated spans make λ_n grow like n² rather than n⁴ and the modes
    // come in groups of 12 (6 equal spans × 2 planes), half of them antisymmetric with a node
    // at the pin (measured, unhinged: 74 % with 0 modes, 12 % with 12–48, 7.6 % with 72–96); with the
    // residual-flexibility correction it is exact (1e-9 of the full deflection).
    let beam = CrankshaftBeam::default();
    let f = pin_forces();
    let scale = max_abs(f.iter().flat_map(|x| x.iter().copied()));
    for hinged in [false, true] {
        let opts = BeamModelOptions {
            hinged_at_journals: hinged,
            elements_per_segment: 1,
        };
        let model = CrankshaftModel::new(&beam, &opts).unwrap();
        let full = model.static_rigid_supports(&f).unwrap();
        let pin_full: Vec<[f64; 2]> = (0..6)
            .map(|k| {
                model
                    .layout
                    .node_displacement(&full.displacement, model.layout.pin_node(k))
                    .u_m
            })
            .collect();
        let umax = max_abs(pin_full.iter().flat_map(|x| x.iter().copied()));
        let mut prev = f64::INFINITY;
        for n_modes in [0, 12, 24, 48, 72, 96] {
            let red = model.reduce(n_modes).unwrap();
            assert_eq!(red.n_boundary, if hinged { 38 } else { 28 });
            let (q, loads) = red.static_rigid_supports(&f).unwrap();
            let err = max_abs(
                (0..7)
                    .flat_map(|j| (0..2).map(move |c| (j, c)))
                    .map(|(j, c)| loads[j][c] - full.bearing_loads[j][c]),
            );
            assert!(
                err <= 1e-9 * scale,
                "n_modes {n_modes}: reaction error {err}"
            );
            // Journal tilts are boundary DOFs: exact too.
            for j in 0..7 {
                let a = red.journal_displacement(&q, j);
                let b = model
                    .layout
                    .node_displacement(&full.displacement, model.layout.journal_node(j));
                for c in 0..2 {
                    assert!((a.tilt_left[c] - b.tilt_left[c]).abs() < 1e-9 * umax);
                    assert!((a.tilt_right[c] - b.tilt_right[c]).abs() < 1e-9 * umax);
                }
            }
            let u = red.recover(&q);
            let uc = red.recover_with_static_correction(&q, &f).unwrap();
            let (mut e_plain, mut e_corr) = (0.0f64, 0.0f64);
            for (k, pf) in pin_full.iter().enumerate() {
                let n = red.layout.pin_node(k);
                let a = red.layout.node_displacement(&u, n).u_m;
                let b = red.layout.node_displacement(&uc, n).u_m;
                // The single-node recovery gives the same numbers (round-off).
                let a1 = red.node_displacement(&q, n, None).unwrap().u_m;
                let b1 = red.node_displacement(&q, n, Some(&f)).unwrap().u_m;
                for c in 0..2 {
                    assert!((a1[c] - a[c]).abs() < 1e-12 * umax);
                    assert!((b1[c] - b[c]).abs() < 1e-12 * umax);
                }
                for c in 0..2 {
                    e_plain = e_plain.max((a[c] - pf[c]).abs());
                    e_corr = e_corr.max((b[c] - pf[c]).abs());
                }
            }
            eprintln!(
                "CB hinged={hinged} n_modes={n_modes}: reaction err {:.1e}, pin defl. err \
                 plain {:.2e}, corrected {:.1e} (of {:.2e} m)",
                err / scale,
                e_plain / umax,
                e_corr / umax,
                umax
            );
            assert!(e_corr <= 1e-9 * umax);
            // Modal truncation error in the pin deflection falls as modes are added
            // (energy-norm monotone; pointwise allowed a hair of slack).
            assert!(e_plain <= prev * (1.0 + 1e-6) + 1e-12 * umax);
            prev = e_plain;
        }
        assert!(
            prev < 0.1 * umax,
            "96 modes should give the pin deflection to 10 %"
        );
    }
}

#[test]
fn craig_bampton_frequencies_converge_from_above() {
    // Craig–Bampton is a Rayleigh–Ritz reduction on nested subspaces: every reduced frequency
    // is ≥ the full model's and does not rise as modes are added (1e-8 relative slack: the
    // eigen-solver's absolute error ε·λ_max is ~1e-9 of the lowest free–free λ here); with all
    // interior modes it is exact (1e-7, same reason). Measured convergence of the 8 lowest
    // elastic frequencies: 7e-3 (supported) / 1.4e-3 (free) at 24 modes, 3e-4 / 1e-4 at 72.
    let beam = CrankshaftBeam::default();
    let opts = BeamModelOptions {
        elements_per_segment: 1,
        ..Default::default()
    };
    let model = CrankshaftModel::new(&beam, &opts).unwrap();
    let n_interior = model.n_dofs() - 28;
    for (supports, skip) in [(Supports::Rigid, 0), (Supports::Free, 4)] {
        let full = model.natural_frequencies_hz(supports).unwrap();
        assert!(
            full[..skip].iter().all(|&f| f < 1e-3 * full[skip]),
            "rigid-body modes"
        );
        let n_check = 8;
        let mut prev: Option<Vec<f64>> = None;
        for n_modes in [0, 4, 12, 24, 48, 72, n_interior] {
            let red = model.reduce(n_modes).unwrap();
            let fr = red.natural_frequencies_hz(supports).unwrap();
            for i in skip..skip + n_check {
                assert!(
                    fr[i] >= full[i] * (1.0 - 1e-9),
                    "{supports:?} {n_modes}: mode {i}"
                );
                if let Some(p) = &prev {
                    assert!(fr[i] <= p[i] * (1.0 + 1e-9), "{supports:?} {n_modes}: rose");
                }
            }
            let worst = (skip..skip + n_check)
                .map(|i| fr[i] / full[i] - 1.0)
                .fold(0.0, f64::max);
            eprintln!(
                "CB {supports:?} n_modes={n_modes}: lowest elastic {:.1} Hz (full {:.1}), worst \
                 rel. excess of {n_check} modes {worst:.2e}",
                fr[skip], full[skip]
            );
            if n_modes == n_interior {
                assert!(worst < 1e-7);
            }
            if n_modes == 24 {
                assert!(worst < 2e-2, "24 modes should give 8 frequencies to 2 %");
            }
            if n_modes == 72 {
                assert!(worst < 1e-3, "72 modes should give 8 frequencies to 0.1 %");
            }
            prev = Some(fr);
        }
    }
}

#[test]
fn mass_matrix_carries_the_segment_masses() {
    // rᵀ M r for a unit translation r in x (or y) is the total mass: the consistent Timoshenko
    // mass integrates ρA exactly (round-off, 1e-12). Also through the reduction: a unit
    // translation of all journals is a rigid translation (constraint modes reproduce it).
    for hinged in [false, true] {
        for n_sub in [1, 3] {
            let beam = CrankshaftBeam::default();
            let opts = BeamModelOptions {
                hinged_at_journals: hinged,
                elements_per_segment: n_sub,
            };
            let model = CrankshaftModel::new(&beam, &opts).unwrap();
            let expect = beam.total_mass_kg();
            let red = model.reduce(if n_sub == 1 { 6 } else { 0 }).unwrap();
            for c in 0..2 {
                let mut r = DVector::zeros(model.n_dofs());
                for d in &model.layout.dofs {
                    r[if c == 0 { d.ux } else { d.uy }] = 1.0;
                }
                let m = (r.transpose() * &model.m * &r)[(0, 0)];
                assert!((m - expect).abs() < 1e-12 * expect, "{m} vs {expect}");
                let mut q = DVector::zeros(red.n_reduced());
                for d in &red.journal_dofs {
                    q[if c == 0 { d.ux } else { d.uy }] = 1.0;
                }
                let mr = (q.transpose() * &red.m * &q)[(0, 0)];
                assert!(
                    (mr - expect).abs() < 1e-10 * expect,
                    "reduced {mr} vs {expect}"
                );
            }
        }
    }
}

fn asym(a: &DMatrix<f64>) -> f64 {
    (a - a.transpose()).abs().max() / a.abs().max()
}

#[test]
fn matrices_are_symmetric_and_definite() {
    // Assembled matrices are symmetric exactly (each element matrix is); reduced ones are
    // symmetrized congruences. K on rigid supports and M are positive definite (Cholesky
    // succeeds); free–free K has exactly the 4 rigid-body zero modes, plus 2 mechanisms per
    // hinge (5 hinged inner journals → 14). Zero = below 1e-9 of the largest eigenvalue.
    let beam = CrankshaftBeam::default();
    for hinged in [false, true] {
        let opts = BeamModelOptions {
            hinged_at_journals: hinged,
            elements_per_segment: 1,
        };
        let model = CrankshaftModel::new(&beam, &opts).unwrap();
        assert_eq!(asym(&model.k), 0.0);
        assert_eq!(asym(&model.m), 0.0);
        assert!(model.m.clone().cholesky().is_some());
        let free: Vec<usize> = (0..model.n_dofs())
            .filter(|d| !model.layout.support_dofs().contains(d))
            .collect();
        let kff = DMatrix::from_fn(free.len(), free.len(), |i, j| model.k[(free[i], free[j])]);
        assert!(
            kff.cholesky().is_some(),
            "supported K not positive definite"
        );
        // Mass-scaled so that the zero test is dimensionally clean.
        let ev = model.natural_frequencies_hz(Supports::Free).unwrap();
        let zeros = ev.iter().filter(|&&f| f < 1e-4 * ev[ev.len() - 1]).count();
        assert_eq!(zeros, if hinged { 14 } else { 4 });
        let red = model.reduce(10).unwrap();
        assert!(asym(&red.k) == 0.0 && asym(&red.m) == 0.0);
        assert!(red.m.clone().cholesky().is_some());
        let rf: Vec<usize> = (0..red.n_reduced())
            .filter(|d| !red.support_dofs().contains(d))
            .collect();
        let krf = DMatrix::from_fn(rf.len(), rf.len(), |i, j| red.k[(rf[i], rf[j])]);
        assert!(krf.cholesky().is_some());
    }
}

#[test]
fn bad_inputs_are_errors_naming_the_field() {
    let beam = CrankshaftBeam::default();
    let model = CrankshaftModel::new(&beam, &BeamModelOptions::default()).unwrap();
    let e = model.static_rigid_supports(&[[0.0; 2]; 4]).unwrap_err();
    assert!(e.to_string().contains("pin_forces"), "{e}");
    let mut f = vec![[0.0; 2]; 6];
    f[2][1] = f64::NAN;
    assert!(model
        .static_rigid_supports(&f)
        .unwrap_err()
        .to_string()
        .contains("pin_forces[2][1]"));
    let e = model.reduce(10_000).unwrap_err();
    assert!(e.to_string().contains("n_modes"), "{e}");
    let mut bad = beam.clone();
    bad.throws[1].segments[2].bending_stiffness_nm2 = 0.0;
    let e = CrankshaftModel::new(&bad, &BeamModelOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("throws[1].segments[2].bending_stiffness_nm2"),
        "{e}"
    );
    assert!(matches!(e, CrankshaftError::Invalid { .. }));
}
