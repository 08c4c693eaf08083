//! A compliance matrix condensed from an FE model of the housing, in the film
//! (`lubeopt::elastic::FeCompliance`, `FilmProblem::fe_compliance`) and in a study.
//!
//! The references are closed forms that the FE path must reproduce through its own machinery
//! (interpolation, nodal force sharing, the fixed point on the non-local gap field):
//! - a diagonal matrix on nodes at the cell centres, C_aa = t/(E_c·A), is the column model of
//!   `LayerCompliance`;
//! - adding a rigid "breathing" of the housing, c₀·11ᵀ (every node recedes by c₀ times the
//!   sum of all nodal forces), opens the gap uniformly by c₀·ΣA·p: the same film as the layer
//!   model in a bearing whose clearance is larger by that amount.

use lubeopt::elastic::{FeCompliance, LayerCompliance};
use lubeopt::film::*;
use std::f64::consts::PI;
use std::sync::Arc;

fn layer() -> LayerCompliance {
    LayerCompliance {
        thickness_m: 3e-3,
        youngs_modulus_pa: 90e9,
        poisson_ratio: 0.33,
    }
}

const GRID: Grid = Grid {
    n_axial: 8,
    n_circ: 48,
};

/// The representative bearing, loaded at ε = 0.8 (aligned), piezoviscous oil.
fn problem() -> FilmProblem {
    let mut p = FilmProblem::representative_main_bearing(GRID);
    p.viscosity.alpha_per_pa = 1.5e-8;
    p
}

fn state(p: &FilmProblem) -> JournalState {
    let c = p.geometry.clearance_m;
    JournalState::at(0.1 * c, -0.93 * c)
}

/// Nodes at the cell centres of `GRID` (θ_j = j·Δθ, z_k mid-cell) and a matrix
/// `diag + breathing·11ᵀ`, m/N.
fn fe_on_cells(p: &FilmProblem, diag_m_per_n: f64, breathing_m_per_n: f64) -> FeCompliance {
    let (nz, nc) = (GRID.n_axial, GRID.n_circ);
    let l = p.geometry.length_m;
    let mut th = Vec::new();
    let mut z = Vec::new();
    for j in 0..nc {
        for k in 0..nz {
            th.push(j as f64 * 2.0 * PI / nc as f64);
            z.push(-0.5 * l + (k as f64 + 0.5) * l / nz as f64);
        }
    }
    let n = nz * nc;
    let mut c = vec![breathing_m_per_n; n * n];
    for a in 0..n {
        c[a * n + a] += diag_m_per_n;
    }
    FeCompliance::new(&th, &z, c).unwrap()
}

fn cell_area(p: &FilmProblem) -> f64 {
    p.geometry.radius_m * 2.0 * PI / GRID.n_circ as f64 * p.geometry.length_m / GRID.n_axial as f64
}

fn solve(p: FilmProblem, st: &JournalState) -> FilmSolution {
    let settings = FilmSettings {
        mirror_symmetry: false,
        ..FilmSettings::default()
    };
    FilmSolver::with_problem(p, settings)
        .unwrap()
        .solve(st)
        .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Diagonal nodal compliance on the cell centres = the layer model, in every cell.
/// Tolerance 1e-7: both films are solved to the film tolerance (1e-8 relative residual);
/// the FE path has no non-local part here, so its fixed point ends after one film solve.
#[test]
fn a_diagonal_matrix_on_the_cells_is_the_layer_model() {
    let base = problem();
    let st = state(&base);
    let a = cell_area(&base);
    let mut with_layer = base.clone();
    with_layer.compliance = Some(layer());
    let mut with_fe = base.clone();
    with_fe.fe_compliance = Some(Arc::new(fe_on_cells(
        &base,
        layer().compliance_m_per_pa() / a,
        0.0,
    )));
    // The housing's equivalent column compliance is the layer's.
    let fe = with_fe.fe_compliance.as_ref().unwrap();
    let patches: Vec<lubeopt::elastic::Patch> = (0..GRID.cells())
        .map(|c| lubeopt::elastic::Patch {
            theta_rad: (c / GRID.n_axial) as f64 * 2.0 * PI / GRID.n_circ as f64,
            z_m: -0.5 * base.geometry.length_m
                + ((c % GRID.n_axial) as f64 + 0.5) * base.geometry.length_m / GRID.n_axial as f64,
            area_m2: a,
        })
        .collect();
    let uniform = fe.condense(&patches).mean_uniform_compliance_m_per_pa();
    assert!(rel(uniform, layer().compliance_m_per_pa()) < 1e-12);
    let (l, f) = (solve(with_layer, &st), solve(with_fe, &st));
    let rigid = solve(base, &st);
    // The layer matters here: p_max falls by more than 1 % against the rigid shell.
    assert!(
        l.p_max_pa < 0.99 * rigid.p_max_pa,
        "{} {}",
        l.p_max_pa,
        rigid.p_max_pa
    );
    assert!(
        rel(f.force_n[1], l.force_n[1]) < 1e-7,
        "{:?} {:?}",
        f.force_n,
        l.force_n
    );
    assert!(rel(f.h_min_m, l.h_min_m) < 1e-7);
    let pmax = l.p_max_pa;
    for (x, y) in f.pressure_pa.iter().zip(&l.pressure_pa) {
        assert!((x - y).abs() < 1e-7 * pmax);
    }
}

/// The breathing housing: the FE film equals the layer film at clearance c + c₀·ΣA·p. The
/// breathing opens the gap by ≈ 3 µm (6 % of the clearance), so the films differ clearly
/// from the layer film at the nominal clearance (checked). Tolerance 1e-4 on forces and
/// h_min: the fixed point stops at 1e-6 of the clearance in the gap (55 pm, a gain of order
/// 10 on the force at this ε), and the two films interpolate their flow-factor tables,
/// which are built on their own clearances, at different points (1e-5).
#[test]
fn a_breathing_housing_is_a_larger_clearance() {
    let base = problem();
    let st = state(&base);
    let a = cell_area(&base);
    let c0 = 2e-10; // m/N: 0.2 µm per kN of total radial force
    let mut with_fe = base.clone();
    with_fe.fe_compliance = Some(Arc::new(fe_on_cells(
        &base,
        layer().compliance_m_per_pa() / a,
        c0,
    )));
    let f = solve(with_fe, &st);
    let total: f64 = f.pressure_pa.iter().map(|p| p * a).sum();
    let opening = c0 * total;
    assert!(
        opening > 0.03 * base.geometry.clearance_m,
        "opening {opening}"
    );
    let mut wider = base.clone();
    wider.compliance = Some(layer());
    wider.geometry.clearance_m += opening;
    let w = solve(wider, &st);
    let mut nominal = base.clone();
    nominal.compliance = Some(layer());
    let n = solve(nominal, &st);
    assert!(
        rel(n.force_n[1], w.force_n[1]) > 0.05,
        "the breathing must matter"
    );
    for i in 0..2 {
        assert!(
            rel(f.force_n[i], w.force_n[i]) < 1e-4,
            "F{i}: {} vs {}",
            f.force_n[i],
            w.force_n[i]
        );
    }
    assert!(
        rel(f.h_min_m, w.h_min_m) < 1e-4,
        "{} vs {}",
        f.h_min_m,
        w.h_min_m
    );
}

/// A coarse FE node grid (12 angles × 3 axial positions) with a spreading kernel on three
/// film grids: the non-local fixed point converges on each, and the film converges with the
/// film grid while the FE model stays fixed (the condensation does not depend on the
/// film's cells). Kernel: C_ab = c_s·exp(−d_ab/ℓ), d the arc
/// distance on the bore, ℓ = 20 mm (symmetric, positive definite).
#[test]
fn a_spreading_kernel_converges_with_the_film_grid() {
    let base = problem();
    let r = base.geometry.radius_m;
    let mut th = Vec::new();
    let mut z = Vec::new();
    for j in 0..12 {
        for zk in [-0.02, 0.0, 0.02] {
            th.push(j as f64 * PI / 6.0);
            z.push(zk);
        }
    }
    let n = th.len();
    let mut c = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..n {
            let dth = (th[a] - th[b]).abs();
            let arc = r * dth.min(2.0 * PI - dth);
            let d = arc.hypot(z[a] - z[b]);
            c[a * n + b] = 5e-10 * (-d / 0.02).exp();
        }
    }
    let fe = Arc::new(FeCompliance::new(&th, &z, c).unwrap());
    let mut h = Vec::new();
    for grid in [
        Grid {
            n_axial: 8,
            n_circ: 48,
        },
        Grid {
            n_axial: 16,
            n_circ: 96,
        },
        Grid {
            n_axial: 32,
            n_circ: 192,
        },
    ] {
        let mut p = FilmProblem::representative_main_bearing(grid);
        p.viscosity.alpha_per_pa = 1.5e-8;
        p.fe_compliance = Some(fe.clone());
        let st = state(&p);
        let s = solve(p.clone(), &st);
        p.fe_compliance = None;
        let rigid = solve(p, &st);
        // The housing matters: h_min grows by more than 5 % against the rigid shell.
        assert!(
            s.h_min_m > 1.05 * rigid.h_min_m,
            "{} {}",
            s.h_min_m,
            rigid.h_min_m
        );
        h.push(s.h_min_m);
    }
    // Grid convergence: each refinement at least halves the change in h_min (first order
    // or better), and the finest two agree to 2 %.
    let (d1, d2) = ((h[0] - h[1]).abs(), (h[1] - h[2]).abs());
    assert!(d2 < 0.5 * d1, "{h:?}");
    assert!(rel(h[1], h[2]) < 0.02, "{h:?}");
}

/// A study whose main bearings sit in the committed example housing
/// (`studies/fe-compliance/`, a synthetic spreading kernel) runs end to end on determinate
/// loads: the housing spreads the load (lower peak pressure than the rigid shell, by more
/// than 10 %: 179 against 129 MPa when measured). Bad FE input exits with code 2, naming the
/// key and the file.
#[test]
fn a_study_runs_in_an_fe_housing_and_bad_files_exit_2() {
    use std::process::Command;
    let dir = std::env::temp_dir().join(format!("lubeopt-fe-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let fe_dir = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/fe-compliance");
    let with_fe = |nodes: &str, matrix: &str| {
        lubeopt::study::DEFAULT_ENGINE_STUDY.replacen(
            "\n[main_bearings]\n",
            &format!(
                "\n[main_bearings]\nfe_compliance_nodes = \"{nodes}\"\nfe_compliance_matrix_um_per_kn = \"{matrix}\"\n"
            ),
            1,
        )
    };
    let run = |study: &str, name: &str| {
        let p = dir.join(format!("{name}.toml"));
        std::fs::write(&p, study).unwrap();
        Command::new(env!("CARGO_BIN_EXE_lubeopt"))
            .args(["run", p.to_str().unwrap(), "--condition", "1900rpm"])
            .args(["--grid", "8x64", "--step-deg", "8", "--max-cycles", "3"])
            .args(["--format", "json", "--out"])
            .arg(dir.join(name))
            .output()
            .unwrap()
    };
    let fe = run(
        &with_fe(
            &format!("{fe_dir}/example-housing-nodes.csv"),
            &format!("{fe_dir}/example-housing.mtx"),
        ),
        "fe",
    );
    assert!(
        fe.status.success(),
        "{}",
        String::from_utf8_lossy(&fe.stderr)
    );
    let rigid = run(lubeopt::study::DEFAULT_ENGINE_STUDY, "rigid");
    assert!(rigid.status.success());
    let v = |o: &std::process::Output| -> serde_json::Value {
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (vf, vr) = (v(&fe), v(&rigid));
    let (pf, pr) = (
        vf["max_p_max_mpa"].as_f64().unwrap(),
        vr["max_p_max_mpa"].as_f64().unwrap(),
    );
    assert!(
        pf < 0.9 * pr,
        "p_max {pf} MPa in the housing, {pr} MPa rigid"
    );
    assert!(vf["min_h_min_um"].as_f64().unwrap() > 0.0);
    // Relative paths are the study file's; a nodes file without z_mm is refused.
    std::fs::write(dir.join("nodes.csv"), "theta_deg,zz\n0,0\n").unwrap();
    let bad = run(
        &with_fe("nodes.csv", &format!("{fe_dir}/example-housing.mtx")),
        "bad",
    );
    assert_eq!(bad.status.code(), Some(2));
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(
        e.contains("main_bearings.fe_compliance_matrix_um_per_kn")
            && e.contains("nodes.csv")
            && e.contains("z_mm"),
        "{e}"
    );
    assert!(!dir.join("bad").exists(), "nothing written on bad input");
    // One key without the other.
    let half = lubeopt::study::DEFAULT_ENGINE_STUDY.replacen(
        "\n[main_bearings]\n",
        "\n[main_bearings]\nfe_compliance_nodes = \"nodes.csv\"\n",
        1,
    );
    let o = run(&half, "half");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fe_compliance_matrix_um_per_kn"));
    std::fs::remove_dir_all(&dir).ok();
}
