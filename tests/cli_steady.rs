//! The `steady` command end to end: JSON keys, consistency with the library, and bad input
//! (one line on stderr naming the argument and its range, exit code 2, no panic).

use std::process::Command;

fn lubeopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(args)
        .output()
        .expect("run lubeopt")
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn chart_mode_prints_exactly_the_documented_keys() {
    let out = lubeopt(&[
        "steady",
        "--l-over-d",
        "0.5",
        "--eccentricity",
        "0.6",
        "--format",
        "json",
    ]);
    let v = json(&out);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut expect = vec![
        "sommerfeld",
        "attitude_deg",
        "friction_variable",
        "friction_variable_film",
        "flow_variable",
        "side_flow_ratio",
        "p_ratio",
        "h_min_over_c",
        "iterations",
        "solve_ms",
    ];
    expect.sort_unstable();
    assert_eq!(keys, expect);
    // h_min/c = 1 − ε exactly for an aligned rigid journal with a cell at the minimum.
    assert!((v["h_min_over_c"].as_f64().unwrap() - 0.4).abs() < 1e-12);
}

#[test]
fn dimensional_mode_prints_exactly_the_documented_keys_and_carries_the_load() {
    let out = lubeopt(&[
        "steady",
        "--diameter-mm",
        "100",
        "--length-mm",
        "50",
        "--clearance-um",
        "50",
        "--speed-rpm",
        "1900",
        "--load-n",
        "10000",
        "--oil",
        "SAE 0W20",
        "--temperature-c",
        "100",
        "--roughness-um",
        "0.4",
        "--format",
        "json",
    ]);
    let v = json(&out);
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut expect = vec![
        "eccentricity",
        "attitude_deg",
        "h_min_um",
        "p_max_mpa",
        "friction_torque_nm",
        "hydraulic_power_w",
        "asperity_power_w",
        "contact_ratio",
        "flow_lpm",
        "iterations",
        "solve_ms",
    ];
    expect.sort_unstable();
    assert_eq!(keys, expect);
    let eps = v["eccentricity"].as_f64().unwrap();
    let hmin = v["h_min_um"].as_f64().unwrap();
    // Aligned rigid journal: h_min = c(1 − ε) up to the half-cell offset of the grid from
    // the true minimum (cos(0.75°) − 1 ≈ 1e-4 of e).
    assert!(
        (hmin - 50.0 * (1.0 - eps)).abs() < 1e-3 * 50.0,
        "h_min {hmin} vs ε {eps}"
    );
    // Power = torque × ω for the hydraulic part alone cannot exceed the total.
    let p_h = v["hydraulic_power_w"].as_f64().unwrap();
    let m = v["friction_torque_nm"].as_f64().unwrap();
    assert!(p_h > 0.0 && p_h <= m * 1900.0 * std::f64::consts::PI / 30.0 * (1.0 + 1e-12));
}

fn assert_input_error(args: &[&str], names: &str) {
    let out = lubeopt(args);
    assert_eq!(
        out.status.code(),
        Some(2),
        "args {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(names), "stderr must name {names}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.stdout.is_empty(), "nothing on stdout for bad input");
}

#[test]
fn bad_input_is_a_clear_error_with_exit_code_2() {
    let base = [
        "steady",
        "--diameter-mm",
        "100",
        "--length-mm",
        "50",
        "--speed-rpm",
        "1900",
        "--viscosity-pas",
        "0.01",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v: Vec<&'static str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    assert_input_error(
        &with(&["--clearance-um", "-5", "--load-n", "1000"]),
        "--clearance-um",
    );
    assert_input_error(
        &with(&["--clearance-um", "0", "--load-n", "1000"]),
        "--clearance-um",
    );
    assert_input_error(
        &with(&["--clearance-um", "50", "--load-n", "1e9"]),
        "--load-n",
    );
    // A rough film too: its asperity contact carries more, but not beyond 2σ of
    // interference, where the contact model ends. The message names the load it carries there.
    let rough = with(&[
        "--clearance-um",
        "50",
        "--load-n",
        "1e9",
        "--roughness-um",
        "0.5",
        "--grid",
        "12x120",
    ]);
    assert_input_error(&rough, "--load-n");
    let out = lubeopt(&rough);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("2σ into the asperities") && err.contains("ε = 1.0200"),
        "{err}"
    );
    assert_input_error(
        &with(&["--clearance-um", "50", "--load-n", "1000", "--grid", "2x8"]),
        "--grid",
    );
    // An edge relief zone wider than a quarter of the 50 mm width; a depth without a width.
    assert_input_error(
        &with(&[
            "--clearance-um",
            "50",
            "--load-n",
            "1000",
            "--edge-relief-um",
            "10",
            "--edge-relief-width-mm",
            "20",
        ]),
        "--edge-relief-width-mm",
    );
    assert_input_error(
        &with(&[
            "--clearance-um",
            "50",
            "--load-n",
            "1000",
            "--edge-relief-um",
            "10",
        ]),
        "--edge-relief-width-mm",
    );
    assert_input_error(
        &["steady", "--l-over-d", "0.5", "--eccentricity", "1.0"],
        "--eccentricity",
    );
    assert_input_error(
        &["steady", "--l-over-d", "-1", "--eccentricity", "0.5"],
        "--l-over-d",
    );
    assert_input_error(
        &[
            "steady",
            "--diameter-mm",
            "100",
            "--length-mm",
            "50",
            "--clearance-um",
            "50",
            "--speed-rpm",
            "1900",
            "--load-n",
            "1000",
            "--oil",
            "SAE 99W",
            "--temperature-c",
            "100",
        ],
        "--oil",
    );
    assert_input_error(&with(&["--load-n", "1000"]), "--clearance-um");
}
