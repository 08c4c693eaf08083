//! The `transient` command end to end: summary keys, result files, malformed load diagrams
//! (line number, exit code 2) and results left untouched by a failed run.

use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "lubeopt-cli-transient-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(diagram: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args: Vec<String> = [
        "transient",
        "--load-diagram",
        diagram.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--diameter-mm",
        "115",
        "--length-mm",
        "40",
        "--clearance-um",
        "55",
        "--speed-rpm",
        "1900",
        "--viscosity-pas",
        "0.007",
        "--roughness-um",
        "0.5",
        "--grid",
        "12x120",
        "--step-deg",
        "8",
        "--max-cycles",
        "3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(&args)
        .output()
        .unwrap()
}

#[test]
fn transient_writes_results_and_prints_the_documented_summary() {
    let d = tmp("ok");
    let diagram = d.join("load.csv");
    std::fs::write(
        &diagram,
        "crank_angle_deg,fx_n,fy_n\n0,0,-10000\n360,5000,-30000\n",
    )
    .unwrap();
    let out = d.join("result");
    let o = run(&diagram, &out, &["--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut expect = vec![
        "cycles",
        "periodicity_residual",
        "min_h_min_um",
        "min_h_min_crank_deg",
        "max_p_max_mpa",
        "mean_hydraulic_power_w",
        "mean_asperity_power_w",
        "asperity_energy_j_per_cycle",
        "mass_balance_error",
        "wall_s",
    ];
    expect.sort_unstable();
    assert_eq!(keys, expect);
    for f in ["steps.csv", "summary.json", "orbit.svg", "h_min.svg"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let steps = std::fs::read_to_string(out.join("steps.csv")).unwrap();
    // Header plus one row per 8° step of the last cycle.
    assert_eq!(steps.lines().count(), 1 + 90);
    assert!(v["mass_balance_error"].as_f64().unwrap() < 1e-6);
    // The table states the work of the last cycle's steps: every step takes at least one
    // Newton iteration (its first iterate is a new film); some reuse the last LU, so the
    // factorizations per step may fall below one, but not to none.
    let o = run(&diagram, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    let line = table
        .lines()
        .find(|l| l.contains("last cycle: 90 steps, per step"))
        .unwrap_or_else(|| panic!("no work line in\n{table}"));
    let numbers: Vec<f64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    // [90, Newton iterations per step, factorizations per step]
    assert_eq!(numbers.len(), 3, "{line}");
    assert!(numbers[1] >= 1.0 && numbers[2] > 0.1, "{line}");
}

#[test]
fn moments_in_the_diagram_tilt_the_journal_until_the_film_balances_them() {
    let d = tmp("moment");
    let diagram = d.join("load.csv");
    std::fs::write(
        &diagram,
        "crank_angle_deg,fx_n,fy_n,mx_nm,my_nm\n0,0,-10000,0,-4\n360,5000,-30000,2,-12\n",
    )
    .unwrap();
    let out = d.join("result");
    let o = run(&diagram, &out, &["--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("steps.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (ia, my, ty) = (
        col("crank_angle_deg"),
        col("moment_y_nm"),
        col("tilt_y_urad"),
    );
    let mut rows = 0;
    for r in rdr.records() {
        let r = r.unwrap();
        let a: f64 = r[ia].parse().unwrap();
        // The applied moment, linear between the two samples over 720° (periodic).
        let t = if a <= 360.0 {
            a / 360.0
        } else {
            (720.0 - a) / 360.0
        };
        let m_applied = -4.0 + t * (-12.0 + 4.0);
        let m: f64 = r[my].parse().unwrap();
        // Balanced to the step tolerance (1e-6 of the largest load, times L/2).
        assert!(
            (m - m_applied).abs() < 1e-6 * 30_500.0 * 0.02 * 1.01,
            "at {a}°: {m} vs {m_applied}"
        );
        assert!(r[ty].parse::<f64>().unwrap().abs() > 0.0);
        rows += 1;
    }
    assert_eq!(rows, 90);
}

#[test]
fn malformed_diagram_is_an_input_error_and_old_results_survive() {
    let d = tmp("bad");
    let out = d.join("result");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "previous").unwrap();
    let diagram = d.join("load.csv");
    std::fs::write(
        &diagram,
        "crank_angle_deg,fx_n,fy_n\n0,0,-10000\n90,0,NaN\n",
    )
    .unwrap();
    let o = run(&diagram, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("line 3") && err.contains("--load-diagram"),
        "{err}"
    );
    std::fs::write(&diagram, "crank_angle_deg,fx_n\n0,0\n").unwrap();
    let o = run(&diagram, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing column `fy_n`"));
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "previous"
    );
    // No staging folder is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty());
}
