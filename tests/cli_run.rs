//! `lubeopt run`: a study file's condition through all seven main bearings (coarse numerics so
//! the test stays short), the tables it writes, the endurance weighting against a hand
//! computation from conditions.csv, and bad input (exit code 2, nothing overwritten).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lubeopt-cli-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read_csv(p: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h = r.headers().unwrap().clone();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .zip(rec.iter())
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, k: &str) -> f64 {
    row[k]
        .parse()
        .unwrap_or_else(|_| panic!("{k} = {}", row[k]))
}

/// The default engine study reduced to two conditions, coarse numerics.
fn small_study(dir: &Path) -> PathBuf {
    let text = lubeopt::study::DEFAULT_ENGINE_STUDY
        .replace("grid = \"24x240\"", "grid = \"8x64\"")
        .replace("step_deg = 4.0", "step_deg = 8.0")
        .replace("max_cycles = 8", "max_cycles = 3");
    // Keep the 1400 and 1900 rpm conditions, shares 40/60.
    let mut out = String::new();
    for block in text.split("[[condition]]") {
        if out.is_empty() {
            out.push_str(block);
            continue;
        }
        let keep = block.contains("\"1400rpm\"") || block.contains("\"1900rpm\"");
        if keep {
            out.push_str("[[condition]]");
            out.push_str(
                &block
                    .replace("time_share_pct = 34.38", "time_share_pct = 40.0")
                    .replace("time_share_pct = 38.74", "time_share_pct = 60.0"),
            );
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("small.toml");
    std::fs::write(&p, out).unwrap();
    p
}

#[test]
fn one_condition_writes_per_bearing_results_and_json() {
    let dir = tmp("one");
    let study = small_study(&dir);
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--condition",
            "1900rpm",
            "--out",
        ])
        .arg(&out)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["bearings"].as_array().unwrap().len(), 7);
    let rows = read_csv(&out.join("bearings.csv"));
    assert_eq!(rows.len(), 7);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(num(r, "bearing") as usize, i + 1);
        let h = num(r, "min_h_min_um");
        // A loaded main bearing runs well inside its 55 µm clearance with a thin film.
        assert!(h > 0.0 && h < 55.0, "MB{} h_min {h}", i + 1);
        assert!(num(r, "max_p_max_mpa") > 1.0);
        assert!(num(r, "hydraulic_power_w") > 0.0);
        for k in ["contact_ratio", "asperity_power_w"] {
            assert!(num(r, k) >= 0.0);
        }
    }
    // The JSON summary sums what bearings.csv lists.
    let sum: f64 = rows.iter().map(|r| num(r, "hydraulic_power_w")).sum();
    let total = v["hydraulic_power_w"].as_f64().unwrap();
    assert!((sum - total).abs() < 1e-6 * total);
    for f in [
        "steps.csv",
        "loads.svg",
        "orbits.svg",
        "h_min.svg",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // Determinate loads: the steps' loads of all bearings sum to the throw forces, whose
    // vertical mean over a cycle is the mean gas force minus nothing else (rotating and
    // reciprocating inertia average to zero): it points down (−y) at every firing engine.
    let steps = read_csv(&out.join("steps.csv"));
    assert_eq!(steps.len(), 7 * 90);
    let mean_fy: f64 = steps.iter().map(|r| num(r, "load_y_n")).sum::<f64>() / 90.0;
    assert!(mean_fy < 0.0, "mean vertical load {mean_fy}");
}

#[test]
fn all_conditions_weigh_by_time_share() {
    let dir = tmp("all");
    let study = small_study(&dir);
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["run", study.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cond = read_csv(&out.join("conditions.csv"));
    assert_eq!(cond.len(), 2);
    // Hand computation of the weighted hydraulic power from conditions.csv.
    let hand: f64 = cond
        .iter()
        .map(|r| num(r, "time_share_pct") / 100.0 * num(r, "hydraulic_power_w"))
        .sum();
    let end = read_csv(&out.join("endurance.csv"));
    let w = num(&end[0], "hydraulic_power_w");
    assert!((w - hand).abs() < 1e-9 * hand, "{w} vs {hand}");
    // The reference case against itself: no reduction.
    for r in &cond {
        assert!(num(r, "hydraulic_reduction_pct").abs() < 1e-9);
    }
    let bearings = read_csv(&out.join("bearings.csv"));
    assert_eq!(bearings.len(), 14);
    for f in [
        "friction",
        "asperity_friction",
        "h_min_by_bearing",
        "contact_ratio",
    ] {
        for ext in ["svg", "png"] {
            assert!(out.join(format!("{f}.{ext}")).is_file(), "{f}.{ext}");
        }
    }
}

#[test]
fn bad_study_is_exit_2_naming_file_and_field_and_keeps_old_results() {
    let dir = tmp("bad");
    let study = small_study(&dir);
    let text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("clearance_um = 55.0", "clearance_um = 0.2");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "old").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["run", bad.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("main_bearings.clearance_um"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "old"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["run", study.to_str().unwrap(), "--condition", "3000rpm"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1400rpm"));
}

#[test]
fn the_report_explains_the_reductions_and_compares_heat_balance_with_given_rises() {
    // Two oils, two conditions, the heat balance with `compare_with_given`: report.md must
    // carry the friction-vs-viscosity table (n recomputed here from conditions.csv and the
    // oils' Vogel laws) and the heat-balance-vs-given table (its heat-balance column is
    // conditions.csv's reduction).
    let dir = tmp("explain");
    let study = small_study(&dir);
    let text = std::fs::read_to_string(&study).unwrap().replace(
        "[numerics]",
        "[[case]]\nname = \"0w20_t\"\noil = \"SAE 0W20\"\nviscosity_model = \"t\"\n\n[thermal]\nmodel = \"heat_balance\"\ntolerance_k = 1.0\ngrid = \"8x64\"\nstep_deg = 8.0\nmax_cycles = 3\ncompare_with_given = true\n\n[numerics]",
    );
    std::fs::write(&study, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["run", study.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let row = |cond: &str, case: &str| -> Vec<String> {
        report
            .lines()
            .find(|l| l.starts_with(&format!("| {cond} | {case} |")))
            .unwrap_or_else(|| panic!("no row {cond}/{case} in\n{report}"))
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let db = lubeopt::oil::database();
    let cond = read_csv(&out.join("conditions.csv"));
    for name in ["1400rpm", "1900rpm"] {
        let speed = if name == "1400rpm" { 1400.0 } else { 1900.0 };
        let pick = |case: &str| {
            cond.iter()
                .find(|r| num(r, "speed_rpm") == speed && r["case"] == case)
                .unwrap()
        };
        let (b, t) = (pick("15w40_t"), pick("0w20_t"));
        let eta = |oil: &str, r: &HashMap<String, String>| {
            db.get(oil)
                .unwrap()
                .viscosity_pas(num(r, "film_temperature_c"))
        };
        let n = (num(t, "hydraulic_power_w") / num(b, "hydraulic_power_w")).ln()
            / (eta("SAE 0W20", t) / eta("SAE 15W40", b)).ln();
        let cells = row(name, "0w20_t");
        let n_report: f64 = cells[7].parse().unwrap();
        assert!((n_report - n).abs() <= 0.006, "{name}: n {n_report} vs {n}");
        assert!(n > 0.3 && n < 1.1, "{name}: friction ∝ η^{n}");
        // | condition | given rise K | heat balance | given rise | Δ |
        let line = report
            .lines()
            .skip_while(|l| !l.starts_with("## Heat balance against the given rises"))
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no comparison row for {name}"));
        let c: Vec<f64> = line
            .split('|')
            .skip(3)
            .filter_map(|x| x.trim().parse().ok())
            .collect();
        assert!(
            (c[0] - num(t, "hydraulic_reduction_pct")).abs() <= 0.06,
            "{line}"
        );
        assert!((c[2] - (c[0] - c[1])).abs() <= 0.11, "{line}");
    }
}

#[test]
fn the_paper_study_runs_one_condition_on_coarse_numerics() {
    // The committed study file itself, one condition on the exploration grid: every table the
    // issue names, with its columns, and the paper's qualitative findings at this condition.
    let dir = tmp("paper");
    let out = dir.join("out");
    let study = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/paper-15w40-vs-0w20.toml"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(["run", study, "--condition", "1900rpm", "--grid", "8x64"])
        .args(["--step-deg", "8", "--max-cycles", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cond = read_csv(&out.join("conditions.csv"));
    assert_eq!(cond.len(), 3);
    for k in [
        "speed_rpm",
        "case",
        "hydraulic_power_w",
        "asperity_power_w",
        "hydraulic_reduction_pct",
        "asperity_ratio",
        "time_share_pct",
    ] {
        assert!(cond[0].contains_key(k), "conditions.csv lacks {k}");
    }
    let by = |case: &str| cond.iter().find(|r| r["case"] == case).unwrap();
    assert!(num(by("0w20_t"), "hydraulic_reduction_pct") > 0.0);
    assert!(num(by("0w20_t"), "asperity_ratio") > 1.0);
    let bearings = read_csv(&out.join("bearings.csv"));
    assert_eq!(bearings.len(), 21);
    let h = |case: &str, b: &str| {
        bearings
            .iter()
            .find(|r| r["case"] == case && r["bearing"] == b)
            .map(|r| num(r, "min_h_min_um"))
            .unwrap()
    };
    for b in 1..=7 {
        let b = b.to_string();
        assert!(
            h("0w20_t", &b) < h("15w40_t", &b),
            "MB{b}: 0W20 film not thinner"
        );
        assert!(
            h("0w20_tps", &b) >= h("0w20_t", &b),
            "MB{b}: η(T,p,γ̇) below η(T)"
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(
        summary.contains("22.3"),
        "the paper's 1900 rpm reduction:\n{summary}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for s in [
        "## Why the reductions are what they are",
        "## Heat balance against the given rises",
        "## What the model does not do",
    ] {
        assert!(report.contains(s), "report.md lacks {s}");
    }
}

#[test]
fn heat_balance_closes_the_energy_balance_of_every_bearing() {
    // [thermal] model = "heat_balance" on the run's own grid and step: the bearings.csv figures
    // are then those of the balance's last evaluation, and each bearing must satisfy
    // T_film − T_supply = f·(1 − s)·P/(ρ(T)·c_p·Q) to the balance tolerance (1 K here, to keep
    // the test short) plus the rounding of the CSV values.
    let dir = tmp("thermal");
    let study = small_study(&dir);
    let text = std::fs::read_to_string(&study).unwrap().replace(
        "[numerics]",
        "[thermal]\nmodel = \"heat_balance\"\nshare_to_surroundings = 0.2\neffective_rise_fraction = 0.5\noil_heat_capacity_j_kgk = 2000.0\ntolerance_k = 1.0\ngrid = \"8x64\"\nstep_deg = 8.0\nmax_cycles = 3\n\n[numerics]",
    );
    std::fs::write(&study, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--condition",
            "1400rpm",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let oil = lubeopt::oil::database().get("SAE 15W40").unwrap().clone();
    let supply_c = 100.0; // the 1400rpm condition of the default engine
    for r in read_csv(&out.join("bearings.csv")) {
        let t = num(&r, "film_temperature_c");
        let rise = t - supply_c;
        assert!((num(&r, "temperature_rise_k") - rise).abs() < 1e-9);
        let p = num(&r, "hydraulic_power_w") + num(&r, "asperity_power_w");
        let q = num(&r, "edge_flow_lpm") / 6e4;
        let balance = 0.5 * 0.8 * p / (oil.density_kg_m3(t) * 2000.0 * q);
        assert!(
            rise > 0.0 && (rise - balance).abs() <= 1.0 + 1e-6,
            "MB{}: rise {rise} K vs balance {balance} K",
            r["bearing"]
        );
    }
}

#[test]
fn coupled_load_model_tilts_the_journals_and_shares_the_loads_differently() {
    // `--load-model coupled`: the flexible crankshaft on the seven films. The same tables as
    // the determinate run; the journals now tilt (the shaft bends), the films carry moments,
    // the minimum film moves towards an edge at some bearing, and the loads differ from the
    // determinate split. (Force balance and the load limits are checked in crank_train.rs.)
    let dir = tmp("coupled");
    let study = small_study(&dir);
    let run = |model: &str, out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
            .args([
                "run",
                study.to_str().unwrap(),
                "--condition",
                "1900rpm",
                "--max-cycles",
                "2",
                "--load-model",
                model,
                "--out",
            ])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        read_csv(&out.join("steps.csv"))
    };
    let det = run("determinate", &dir.join("det"));
    let cpl = run("coupled", &dir.join("cpl"));
    assert_eq!(cpl.len(), det.len());
    let max_abs = |rows: &[HashMap<String, String>], k: &str| {
        rows.iter().map(|r| num(r, k).abs()).fold(0.0, f64::max)
    };
    assert_eq!(max_abs(&det, "tilt_y_urad"), 0.0);
    // Shaft slopes at the journals of tens of µrad or more under 25 MPa firing.
    assert!(max_abs(&cpl, "tilt_y_urad") > 10.0);
    assert!(max_abs(&cpl, "moment_y_nm") > 1.0);
    assert!(max_abs(&cpl, "h_min_z_mm") > 10.0, "no edge film");
    let rel_diff = det
        .iter()
        .zip(&cpl)
        .map(|(a, b)| (num(a, "load_y_n") - num(b, "load_y_n")).abs())
        .fold(0.0, f64::max)
        / max_abs(&det, "load_y_n");
    assert!(
        rel_diff > 0.02,
        "coupled loads equal the determinate ones ({rel_diff})"
    );
    let rows = read_csv(&dir.join("cpl").join("bearings.csv"));
    assert_eq!(rows.len(), 7);
    assert!(rows.iter().any(|r| num(r, "max_tilt_urad") > 10.0));
    assert!(dir.join("cpl").join("tilts.svg").is_file());
    assert!(!dir.join("det").join("tilts.svg").exists());
    // How the train converged, in the coupled summary only.
    let summary = |d: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(d).join("summary.json")).unwrap())
            .unwrap()
    };
    assert!(summary("det").get("crank_train").is_none());
    let train = &summary("cpl")["crank_train"];
    let count = |k: &str| train[k].as_u64().unwrap_or_else(|| panic!("{k}: {train}"));
    assert!((1..=2).contains(&count("cycles")));
    // Every step takes at least one Newton iteration, and few fall back.
    let steps = 720 / 8;
    assert!(count("newton_iterations") >= steps, "{train}");
    assert!(count("bordered_fallbacks") * 10 <= steps, "{train}");
    assert!(train["film_wall_s"].as_f64().unwrap() > 0.0);
}
