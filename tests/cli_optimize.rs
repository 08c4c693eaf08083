//! `lubeopt optimize` end to end on a tiny study (one operating condition, 8x64 grid, 8°
//! steps, 2 cycles, NSGA-II with population 4 over clearance × roughness): the archive, the
//! Pareto set (feasible and non-dominated within the archive) and the report, and a rerun that
//! resumes from the archive without simulating again.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    common::tmp("cli-opt", name)
}

fn rows(p: &std::path::Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|x| {
            let x = x.unwrap();
            h.iter().cloned().zip(x.iter().map(String::from)).collect()
        })
        .collect()
}

/// The report has a refinement section under `heading`, and a feasible refined design does
/// not have more friction than the search's best (its change in % is ≤ 0, to round-off).
fn assert_refinement_no_worse(report: &str, heading: &str) {
    assert!(report.contains(heading), "{report}");
    let line = report
        .lines()
        .find(|l| l.starts_with("Best found:"))
        .expect("a refined design");
    if line.ends_with(", feasible.") {
        let pct: f64 = line
            .split(" W (")
            .nth(1)
            .unwrap()
            .split(" %")
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(pct <= 1e-9, "{line}");
    }
}

/// `lubeopt optimize FILE --max-evaluations N --out OUT`, which must succeed.
fn optimize(file: &std::path::Path, out: &std::path::Path, max_evaluations: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["optimize", file.to_str().unwrap()])
        .args(["--max-evaluations", max_evaluations])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn study() -> String {
    common::engine_one_condition("1400rpm", "tiny-opt")
        + r#"
[optimize]
case = "15w40_t"
min_h_min_um = 2.0
max_p_max_mpa = 250.0
population = 4
generations = 1
seed = 7
grid = "8x64"
step_deg = 8.0
max_cycles = 3
refine_iterations = 3

[[optimize.variable]]
name = "clearance_um"
lower = 40.0
upper = 70.0

[[optimize.variable]]
name = "roughness_um"
lower = 0.3
upper = 0.6
"#
}

#[test]
fn optimize_writes_a_feasible_front_and_resumes_without_recomputing() {
    let dir = tmp("run");
    let file = dir.join("tiny.toml");
    std::fs::write(&file, study()).unwrap();
    let out = dir.join("out");
    let run = || optimize(&file, &out, "4");
    run();
    let archive = std::fs::read(out.join("evaluations.csv")).unwrap();
    let evals = rows(&out.join("evaluations.csv"));
    // One archive row per evaluation: the 4 of the search, up to 2 per variable for the
    // sensitivities around the search's best design, and the Nelder–Mead refinement's (its
    // simplex of 3, then at most 3 per iteration).
    assert!(
        (5..=20).contains(&evals.len()),
        "{} archive rows",
        evals.len()
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The refinement never ends worse than its feasible start: its best penalised cost is at
    // most the start's friction, so a feasible best has at most the start's friction.
    assert_refinement_no_worse(&report, "## Local refinement (Nelder–Mead");
    assert!(report.contains("## Sensitivities"), "{report}");
    for v in ["| clearance_um |", "| roughness_um |"] {
        assert!(report.contains(v), "no sensitivity row {v}");
    }
    let front = rows(&out.join("pareto.csv"));
    assert!(!front.is_empty());
    let num = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    // Every reported design is feasible: its worst film meets the 2 µm limit and its peak
    // pressure the 250 MPa one.
    for r in &front {
        assert_eq!(r["feasible"], "true");
        assert!(num(r, "min_h_min_um") >= 2.0 && num(r, "max_p_max_mpa") <= 250.0);
    }
    // Non-dominated among the feasible archive designs (friction down, worst film up).
    let feasible: Vec<(f64, f64)> = front
        .iter()
        .map(|r| (num(r, "friction_power_w"), num(r, "min_h_min_um")))
        .collect();
    for (i, a) in feasible.iter().enumerate() {
        for (j, b) in feasible.iter().enumerate() {
            let dominates = b.0 <= a.0 && b.1 >= a.1 && (b.0 < a.0 || b.1 > a.1);
            assert!(i == j || !dominates, "{b:?} dominates {a:?}");
        }
    }
    assert!(out.join("report.md").is_file() && out.join("pareto.svg").is_file());
    // A rerun with the same seed answers every design from the archive: nothing is appended.
    run();
    assert_eq!(std::fs::read(out.join("evaluations.csv")).unwrap(), archive);
}

/// Determinism: two runs of the same study and seed from empty write the same files. The
/// only allowed differences are timings (the report's wall-time line, the archive's `wall_s`)
/// and the order of the archive's rows, which are appended as the parallel evaluations
/// finish.
#[test]
fn the_same_study_and_seed_give_the_same_files() {
    let dir = tmp("determinism");
    let file = dir.join("tiny.toml");
    std::fs::write(&file, study()).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    optimize(&file, &a, "4");
    optimize(&file, &b, "4");
    let mut names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.iter().any(|n| n.ends_with(".svg")), "{names:?}");
    let no_timing = |text: String| -> Vec<String> {
        text.lines()
            .filter(|l| !l.contains("wall time"))
            .map(String::from)
            .collect()
    };
    for name in &names {
        let (pa, pb) = (a.join(name), b.join(name));
        match name.as_str() {
            "evaluations.csv" => {
                let set = |p: &std::path::Path| {
                    let mut v: Vec<Vec<(String, String)>> = rows(p)
                        .into_iter()
                        .map(|r| {
                            let mut kv: Vec<(String, String)> =
                                r.into_iter().filter(|(k, _)| k != "wall_s").collect();
                            kv.sort();
                            kv
                        })
                        .collect();
                    v.sort();
                    v
                };
                assert_eq!(set(&pa), set(&pb), "{name}");
            }
            "report.md" => assert_eq!(
                no_timing(std::fs::read_to_string(&pa).unwrap()),
                no_timing(std::fs::read_to_string(&pb).unwrap()),
                "{name}"
            ),
            _ => assert!(
                std::fs::read(&pa).unwrap() == std::fs::read(&pb).unwrap(),
                "{name} differs between two runs"
            ),
        }
    }
}

#[test]
fn oil_grade_is_a_discrete_variable_inside_sae_j300() {
    let dir = tmp("grade");
    let file = dir.join("grade.toml");
    // Grade × KV100 position in its J300 window × HTHS above the grade minimum, at the study's
    // clearance and roughness; no film limit to speak of, so every design is feasible.
    std::fs::write(
        &file,
        common::engine_one_condition("1400rpm", "tiny-opt")
            + r#"
[optimize]
case = "15w40_t"
min_h_min_um = 0.1
max_p_max_mpa = 500.0
population = 6
generations = 1
seed = 3
grid = "8x64"
step_deg = 8.0
max_cycles = 3
refine_iterations = 2
refine_method = "sqp"

[[optimize.variable]]
name = "grade"
choices = ["0W-16", "15W-40"]

[[optimize.variable]]
name = "kv100_grade_fraction"
lower = 0.1
upper = 0.9

[[optimize.variable]]
name = "hths_above_grade_min_mpas"
lower = 0.05
upper = 0.5
"#,
    )
    .unwrap();
    let out = dir.join("out");
    optimize(&file, &out, "6");
    let num = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    // The SQP refinement (grade held) ran and, from a feasible start, ends no worse: its best
    // merit point is feasible with at most the start's friction, or infeasible.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_refinement_no_worse(&report, "## Local refinement (SQP");
    // Every archived design names a choice: the grade column holds an index 0 or 1.
    let evals = rows(&out.join("evaluations.csv"));
    for r in &evals {
        let g = num(r, "grade");
        assert!(g == 0.0 || g == 1.0, "grade {g}");
    }
    // The front: each design's oil inside its J300 grade (SAE J300 2015: 0W-16 KV100
    // [6.1, 8.2) mm²/s, HTHS ≥ 2.3; 15W-40 [12.5, 16.3), HTHS ≥ 3.7), at the fraction asked.
    let front = rows(&out.join("pareto.csv"));
    assert!(!front.is_empty());
    let mut best = HashMap::new();
    for r in &front {
        let (lo, hi, hths_min) = match r["grade"].as_str() {
            "0W-16" => (6.1, 8.2, 2.3),
            "15W-40" => (12.5, 16.3, 3.7),
            g => panic!("grade {g}"),
        };
        assert_eq!(r["oil_grade"], r["grade"]);
        let kv = num(r, "kv100_mm2_s");
        let f = num(r, "kv100_grade_fraction");
        assert!(
            (kv - (lo + f * (hi - lo))).abs() < 1e-9,
            "KV100 {kv} at fraction {f}"
        );
        let h = num(r, "hths_mpas");
        assert!((h - hths_min - num(r, "hths_above_grade_min_mpas")).abs() < 1e-9);
        let e = best
            .entry(r["grade"].clone())
            .or_insert((f64::INFINITY, 0.0f64));
        e.0 = e.0.min(num(r, "friction_power_w"));
        e.1 = e.1.max(num(r, "min_h_min_um"));
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Recommended design per oil grade"),
        "{report}"
    );
    // Physics: the thin 0W-16 has less viscous friction than any 15W-40 on the front, and a
    // thinner film (both grades on the front because each wins one objective).
    if let (Some(thin), Some(thick)) = (best.get("0W-16"), best.get("15W-40")) {
        assert!(thin.0 < thick.0, "0W-16 {thin:?} vs 15W-40 {thick:?}");
        assert!(thin.1 < thick.1, "0W-16 {thin:?} vs 15W-40 {thick:?}");
    }
    assert!(
        best.contains_key("0W-16"),
        "the lowest-friction design is a 0W-16: {best:?}"
    );
    assert!(out.join("friction_vs_kv100_grade_fraction.svg").is_file());
    assert!(out.join("h_min_margin_by_bearing.svg").is_file());
}

#[test]
fn the_recommendation_is_checked_on_a_finer_grid_when_asked() {
    let dir = tmp("check");
    let file = dir.join("tiny.toml");
    let text = study().replace(
        "refine_iterations = 3",
        "refine_iterations = 0\nconfirm = 2\nconfirm_grid = \"8x64\"\nconfirm_step_deg = 8.0\n\
         check_grid = \"12x96\"",
    );
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    optimize(&file, &out, "4");
    let evals = rows(&out.join("evaluations.csv"));
    let checks: Vec<&HashMap<String, String>> = evals
        .iter()
        .filter(|r| r["fidelity"].starts_with("12x96@8deg #"))
        .collect();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    if !report.contains("**Recommended, feasible at full numerics") {
        // No confirmed design is feasible: nothing to check.
        assert!(checks.is_empty(), "{report}");
        return;
    }
    // The recommendation first; more only while a check is infeasible.
    assert!(
        (1..=3).contains(&checks.len()),
        "archived checks: {evals:?}"
    );
    let line = report
        .lines()
        .find(|l| l.starts_with("**Checked on a finer grid (`12x96@8deg #"))
        .unwrap_or_else(|| panic!("no check paragraph:\n{report}"));
    // The report quotes the archived check: its worst film is the archive's (sign flipped
    // in the objective column).
    let h: f64 = -checks[0]["neg_min_h_min_um"].parse::<f64>().unwrap();
    assert!(
        line.contains(&format!("worst film {h:.3} µm")),
        "{line} vs {h}"
    );
    // And the check is of the recommended design: the confirmed row with the same variables.
    let same = evals.iter().any(|r| {
        r["fidelity"].starts_with("8x64@8deg #")
            && r["clearance_um"] == checks[0]["clearance_um"]
            && r["roughness_um"] == checks[0]["roughness_um"]
    });
    assert!(same, "the checked design was not confirmed");
    assert!(report.contains("| MB7 |"), "per-bearing table");
}

#[test]
fn the_recommendation_is_checked_with_coupled_loads_when_asked() {
    let dir = tmp("coupled");
    let file = dir.join("tiny.toml");
    let text = study().replace(
        "refine_iterations = 3",
        "refine_iterations = 0\nconfirm = 2\nconfirm_grid = \"8x64\"\nconfirm_step_deg = 8.0\n\
         coupled_check = true",
    );
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    optimize(&file, &out, "4");
    let evals = rows(&out.join("evaluations.csv"));
    let coupled: Vec<&HashMap<String, String>> = evals
        .iter()
        .filter(|r| r["fidelity"].starts_with("8x64@8deg coupled #"))
        .collect();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    if !report.contains("**Recommended, feasible at full numerics") {
        // No confirmed design is feasible: nothing recommended, nothing to check.
        assert!(coupled.is_empty(), "{report}");
        return;
    }
    // One coupled run, of the recommended (confirmed) design, in its own fidelity: the
    // coupled model has its own model key.
    assert_eq!(coupled.len(), 1, "archived coupled checks: {evals:?}");
    let same = evals.iter().any(|r| {
        r["fidelity"].starts_with("8x64@8deg #")
            && r["clearance_um"] == coupled[0]["clearance_um"]
            && r["roughness_um"] == coupled[0]["roughness_um"]
    });
    assert!(same, "the coupled check is not of a confirmed design");
    let line = report
        .lines()
        .find(|l| l.starts_with("**Checked with the coupled crank train (`8x64@8deg coupled #"))
        .unwrap_or_else(|| panic!("no coupled paragraph:\n{report}"));
    if coupled[0]["status"] == "ok" {
        let h: f64 = -coupled[0]["neg_min_h_min_um"].parse::<f64>().unwrap();
        assert!(
            line.contains(&format!("worst film {h:.3} µm")),
            "{line} vs {h}"
        );
    }
    // A re-run finds it in the archive.
    optimize(&file, &out, "4");
    assert_eq!(rows(&out.join("evaluations.csv")).len(), evals.len());
}

/// Under coupled loads the tilted journals close every design's film at a bearing edge, so
/// the study trades friction against the wear proxy instead, with the film limit relaxed to a
/// mean-plane overlap: every evaluation runs the coupled crank train, archived as such, and
/// the front is feasible and non-dominated in friction and asperity friction energy.
#[test]
fn a_coupled_study_trades_friction_against_the_wear_proxy() {
    let dir = tmp("coupled-wear");
    let file = dir.join("tiny.toml");
    let text = study()
        .replace("min_h_min_um = 2.0", "min_h_min_um = -2.0")
        .replace(
            "max_p_max_mpa = 250.0",
            "max_p_max_mpa = 2000.0\nmax_asperity_energy_kj_per_h = 8.0",
        )
        .replace("refine_iterations = 3", "refine_iterations = 0");
    std::fs::write(&file, text).unwrap();
    // The overrides on the command line, and the output folder they imply.
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_lubeopt"))
            .current_dir(&dir)
            .args(["optimize", "tiny.toml", "--max-evaluations", "4"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[
        "--load-model",
        "coupled",
        "--second-objective",
        "asperity-energy",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("results").join("tiny-opt-coupled-wear");
    let archive = out.join("evaluations.csv");
    let header = std::fs::read_to_string(&archive).unwrap();
    assert!(
        header.starts_with(
            "id,clearance_um,roughness_um,friction_power_w,asperity_energy_kj_per_h,h_min_margin_um"
        ),
        "{header}"
    );
    let evals = rows(&archive);
    assert!(evals.len() >= 4);
    for r in &evals {
        assert!(r["fidelity"].starts_with("8x64@8deg coupled #"), "{r:?}");
    }
    let num = |r: &HashMap<String, String>, k: &str| -> f64 { r[k].parse().unwrap() };
    // Seed 7 finds feasible designs here (three on the front when this was written).
    let front = rows(&out.join("pareto.csv"));
    assert!(!front.is_empty(), "no feasible design");
    for r in &front {
        assert_eq!(r["feasible"], "true");
        assert!(num(r, "asperity_energy_kj_per_h") <= 8.0, "{r:?}");
        assert!(r["fidelity"].contains(" coupled #"), "{r:?}");
    }
    // Non-dominated among the feasible archive rows: none has both less friction and less
    // wear (the archive's own objective columns).
    let feasible: Vec<(f64, f64)> = evals
        .iter()
        .filter(|r| {
            r["status"] == "ok"
                && [
                    "h_min_margin_um",
                    "p_max_margin_mpa",
                    "asperity_energy_margin_kj_per_h",
                ]
                .iter()
                .all(|m| num(r, m) >= 0.0)
        })
        .map(|r| {
            (
                num(r, "friction_power_w"),
                num(r, "asperity_energy_kj_per_h"),
            )
        })
        .collect();
    for r in &front {
        let a = (
            num(r, "friction_power_w"),
            num(r, "asperity_energy_kj_per_h"),
        );
        for b in &feasible {
            let dominates = b.0 <= a.0 && b.1 <= a.1 && (b.0 < a.0 || b.1 < a.1);
            assert!(!dominates, "{b:?} dominates {a:?}");
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("the wear proxy"), "{report}");
    assert!(report.contains("flexible crankshaft"), "{report}");
    assert!(out.join("pareto.svg").is_file());
    // The same folder with the other objective: refused (exit 2) before anything is
    // simulated, and the archive is left as it was.
    let before = std::fs::read(&archive).unwrap();
    let o = run(&["--load-model", "coupled", "--out", out.to_str().unwrap()]);
    let msg = common::refused(&o);
    assert!(
        msg.contains("header does not match") && msg.contains("--out"),
        "{msg}"
    );
    assert_eq!(std::fs::read(&archive).unwrap(), before);
}
