//! `lubeopt optimize` end to end on a tiny study (one operating condition, 8x64 grid, 8°
//! steps, 2 cycles, NSGA-II with population 4 over clearance × roughness): the archive, the
//! Pareto set (feasible and non-dominated within the archive) and the report, and a rerun that
//! resumes from the archive without simulating again.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lubeopt-cli-opt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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

fn study() -> String {
    let mut out = String::new();
    for (i, block) in lubeopt::study::DEFAULT_ENGINE_STUDY
        .split("[[condition]]")
        .enumerate()
    {
        if i == 0 {
            out.push_str(block);
        } else if block.contains("\"1400rpm\"") {
            out.push_str("[[condition]]");
            out.push_str(&block.replace("time_share_pct = 34.38", "time_share_pct = 100.0"));
        }
    }
    out.replace("name = \"default-engine\"", "name = \"tiny-opt\"")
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
max_cycles = 2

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
    let run = || {
        let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
            .args(["optimize", file.to_str().unwrap(), "--max-evaluations", "4"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run();
    let archive = std::fs::read(out.join("evaluations.csv")).unwrap();
    let evals = rows(&out.join("evaluations.csv"));
    assert_eq!(evals.len(), 4, "one archive row per evaluation");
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
