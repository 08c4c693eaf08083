//! `lubeopt sweep` and `lubeopt merge` on a tiny study (one operating condition, 8x64 grid,
//! 8° steps, 2 cycles, a 2 × 2 full factorial over clearance × roughness): the table and maps
//! of a whole sweep, shards merged into the same result with no design lost or repeated, a
//! rerun that simulates nothing, and bad input (exit code 2 naming the field).

mod common;

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const H_LIMIT_UM: f64 = 2.5;

fn tmp(name: &str) -> PathBuf {
    common::tmp("cli-sweep", name)
}

/// The default engine with only its 1900 rpm condition, an [optimize] design space at the
/// tiny fidelity and the given [sweep] section.
fn study_text(sweep: &str) -> String {
    common::engine_one_condition("1900rpm", "tiny")
        + &format!(
            r#"
[optimize]
case = "15w40_t"
min_h_min_um = {H_LIMIT_UM}
max_p_max_mpa = 250.0
grid = "8x64"
step_deg = 8.0
max_cycles = 3

[[optimize.variable]]
name = "clearance_um"
lower = 40.0
upper = 70.0

[[optimize.variable]]
name = "roughness_um"
lower = 0.3
upper = 0.6

[sweep]
{sweep}
"#
        )
}

fn write_study(dir: &Path, file: &str, sweep: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, study_text(sweep)).unwrap();
    p
}

const FACTORIAL: &str = "method = \"full_factorial\"\nlevels = 2";

fn lubeopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The number printed before `what` in the summary line ("3 simulated now").
fn count(stdout: &str, what: &str) -> usize {
    let at = stdout
        .find(what)
        .unwrap_or_else(|| panic!("{what:?} not in {stdout}"));
    stdout[..at]
        .split_whitespace()
        .last()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no count before {what:?} in {stdout}"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `lubeopt sweep STUDY --out OUT EXTRA…`, which must succeed; its stdout.
fn sweep(study: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["sweep", s(study), "--out", s(out)];
    args.extend(extra);
    ok(lubeopt(&args))
}

fn read_csv(p: &Path) -> Vec<HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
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
        .unwrap_or_else(|_| panic!("{k} = {:?}", row.get(k)))
}

/// Archive ids (first column) of an evaluation archive.
fn ids(p: &Path) -> Vec<String> {
    read_csv(p).iter().map(|r| r["id"].clone()).collect()
}

/// The unsharded sweep, run once for the tests that read it: (study file, output folder).
fn unsharded() -> &'static (PathBuf, PathBuf) {
    static RUN: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tmp("full");
        let study = write_study(&dir, "tiny.toml", FACTORIAL);
        let out = dir.join("out");
        let stdout = sweep(&study, &out, &[]);
        assert_eq!(count(&stdout, "simulated now"), 4, "{stdout}");
        assert_eq!(count(&stdout, "from the archive"), 0, "{stdout}");
        (study, out)
    })
}

#[test]
fn full_sweep_writes_one_row_per_design_and_the_maps() {
    let (_, out) = unsharded();
    let rows = read_csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 4);
    // The 2 × 2 grid, roughness fastest.
    let designs: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (num(r, "clearance_um"), num(r, "roughness_um")))
        .collect();
    assert_eq!(
        designs,
        [(40.0, 0.3), (40.0, 0.6), (70.0, 0.3), (70.0, 0.6)]
    );
    for r in &rows {
        assert_eq!(r["status"], "ok", "{r:?}");
        let (f, hy, asp) = (
            num(r, "friction_power_w"),
            num(r, "hydraulic_power_w"),
            num(r, "asperity_power_w"),
        );
        assert!(f > 0.0 && hy > 0.0 && asp >= 0.0, "{r:?}");
        assert!((f - hy - asp).abs() <= 1e-9 * f, "{r:?}");
        let (h, p) = (num(r, "min_h_min_um"), num(r, "max_p_max_mpa"));
        assert!(h > 0.0 && h < 40.0 && p > 1.0, "{r:?}");
        let feasible = h >= H_LIMIT_UM && p <= 250.0;
        assert_eq!(r["feasible"], feasible.to_string(), "{r:?}");
    }
    // Petroff: at each roughness the wider clearance has less friction.
    for j in 0..2 {
        assert!(num(&rows[2 + j], "friction_power_w") < num(&rows[j], "friction_power_w"));
    }
    let svg = std::fs::read_to_string(out.join("sweep_maps.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
    for r in &rows {
        let v = format!("\n{:.0}\n", num(r, "friction_power_w"));
        assert!(
            svg.contains(&v),
            "friction value {v:?} not written in its cell"
        );
    }
    for label in ["clearance (µm)", "roughness (µm)", "15w40_t", "Feasible"] {
        assert!(svg.contains(label), "{label}");
    }
}

#[test]
fn shards_then_merge_reproduce_the_unsharded_sweep() {
    // The shards run while the unsharded sweep runs in another test's thread.
    let dir = tmp("shards").join("out");
    let study = &write_study(dir.parent().unwrap(), "tiny.toml", FACTORIAL);
    // Shard 1 of 2 in two runs (one new design each), then shard 2 of 2.
    let first = sweep(study, &dir, &["--shard", "1/2", "--max-evaluations", "1"]);
    assert_eq!(count(&first, "simulated now"), 1, "{first}");
    assert_eq!(count(&first, "left"), 1, "{first}");
    let again = sweep(study, &dir, &["--shard", "1/2"]);
    assert_eq!(count(&again, "simulated now"), 1, "{again}");
    assert_eq!(count(&again, "from the archive"), 1, "{again}");
    let second = sweep(study, &dir, &["--shard", "2/2", "--threads", "2"]);
    assert_eq!(count(&second, "simulated now"), 2, "{second}");
    assert!(!dir.join("sweep.csv").exists(), "a shard wrote the table");
    assert!(!dir.join("evaluations.csv").exists());
    let a = ids(&dir.join("evaluations.shard-1-of-2.csv"));
    let b = ids(&dir.join("evaluations.shard-2-of-2.csv"));
    assert_eq!((a.len(), b.len()), (2, 2));
    let union: HashSet<&String> = a.iter().chain(&b).collect();
    assert_eq!(union.len(), 4, "a design is in both shards");
    let (_, full) = unsharded();
    let whole: HashSet<String> = ids(&full.join("evaluations.csv")).into_iter().collect();
    assert_eq!(union, whole.iter().collect::<HashSet<_>>());

    let merged = ok(lubeopt(&["merge", s(&dir)]));
    assert_eq!(count(&merged, "designs"), 4, "{merged}");
    assert_eq!(count(&merged, "duplicates"), 0, "{merged}");
    assert_eq!(ids(&dir.join("evaluations.csv")).len(), 4);
    let tables = sweep(study, &dir, &[]);
    assert_eq!(count(&tables, "simulated now"), 0, "{tables}");
    assert_eq!(count(&tables, "from the archive"), 4, "{tables}");
    for f in ["sweep.csv", "sweep_maps.svg"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(full.join(f)).unwrap(),
            "{f} of the merged shards differs from the unsharded sweep's"
        );
    }
    // Merging again changes nothing: every row is a duplicate of the merged archive's.
    let twice = ok(lubeopt(&["merge", s(&dir)]));
    assert_eq!(count(&twice, "designs"), 4, "{twice}");
    assert_eq!(count(&twice, "duplicates"), 4, "{twice}");
    assert_eq!(count(&twice, "conflicting"), 0, "{twice}");
}

#[test]
fn rerun_of_a_finished_sweep_recomputes_nothing() {
    let (study, full) = unsharded();
    let dir = tmp("rerun");
    for f in ["evaluations.csv", "sweep.csv"] {
        std::fs::copy(full.join(f), dir.join(f)).unwrap();
    }
    let before = std::fs::read_to_string(dir.join("evaluations.csv")).unwrap();
    let stdout = sweep(study, &dir, &[]);
    assert_eq!(count(&stdout, "simulated now"), 0, "{stdout}");
    assert_eq!(count(&stdout, "from the archive"), 4, "{stdout}");
    assert_eq!(
        std::fs::read_to_string(dir.join("evaluations.csv")).unwrap(),
        before,
        "the archive changed"
    );
    assert_eq!(
        std::fs::read(dir.join("sweep.csv")).unwrap(),
        std::fs::read(full.join("sweep.csv")).unwrap()
    );
}

#[test]
fn bad_shard_and_bad_sweep_fields_exit_2_naming_the_field() {
    let dir = tmp("bad");
    let study = write_study(&dir, "tiny.toml", FACTORIAL);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("sweep.csv"), "old").unwrap();
    let fails = |args: &[&str], needles: &[&str]| {
        let err = common::refused(&lubeopt(args));
        for n in needles {
            assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
        }
    };
    for shard in ["3/2", "0/2", "1/0", "one/two", "2"] {
        fails(
            &["sweep", s(&study), "--shard", shard, "--out", s(&out)],
            &["--shard", "1 <= K <= N"],
        );
    }
    let cases = [
        ("levels.toml", "method = \"full_factorial\"\nlevels = 0", "sweep.levels", "1 to 1000"),
        (
            "variable.toml",
            "method = \"full_factorial\"\nlevels = 2\nvariables = [\"width_mm\"]",
            "sweep.variables[0]",
            "clearance_um, roughness_um",
        ),
        ("method.toml", "method = \"sobol\"\nsamples = 4", "sweep.method", "latin_hypercube"),
        ("lhs.toml", "method = \"latin_hypercube\"", "sweep.samples", "1 to"),
        (
            "fixed.toml",
            "method = \"full_factorial\"\nlevels = 2\nvariables = [\"clearance_um\"]\nfixed = { roughness_um = 3.0 }",
            "sweep.fixed.roughness_um",
            "0.3 to 0.6",
        ),
    ];
    for (file, sweep, field, allowed) in cases {
        let p = write_study(&dir, file, sweep);
        fails(&["sweep", s(&p), "--out", s(&out)], &[file, field, allowed]);
    }
    fails(
        &["sweep", s(&study), "--out", s(&out), "--threads", "0"],
        &["--threads"],
    );
    // Nothing of the old results was touched, and no archive was started.
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        "old"
    );
    assert!(!out.join("evaluations.csv").exists());
    // A study without [sweep]; merge of a folder without shards; an archive of another layout.
    let text = study_text(FACTORIAL);
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, text.split("[sweep]").next().unwrap()).unwrap();
    fails(
        &["sweep", s(&plain), "--out", s(&out)],
        &["plain.toml", "sweep"],
    );
    fails(&["merge", s(&out)], &["no shard archives"]);
    std::fs::write(
        out.join("evaluations.csv"),
        "id,x0,f0,status,reason,wall_s,fidelity\n",
    )
    .unwrap();
    fails(
        &["sweep", s(&study), "--out", s(&out)],
        &["evaluations.csv", "header"],
    );
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        "old"
    );
}

#[test]
fn the_feed_groove_position_is_a_design_variable() {
    // The default engine's end bearings meet their groove (90°, towards the cylinders) under
    // the upward load near 400° at 1900 rpm, and it costs them most of their film
    // (BENCHMARKS.md, session 13). Swept: the groove at 0° and at 90°, clearance and
    // roughness at their midpoints.
    let dir = tmp("groove");
    let text =
        study_text("method = \"full_factorial\"\nlevels = 2\nvariables = [\"groove_center_deg\"]")
            .replace(
            "[[optimize.variable]]\nname = \"clearance_um\"",
            "[[optimize.variable]]\nname = \"groove_center_deg\"\nlower = 0.0\nupper = 90.0\n\n\
             [[optimize.variable]]\nname = \"clearance_um\"",
        );
    let study = dir.join("groove.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.join("out");
    sweep(&study, &out, &[]);
    let rows = read_csv(&out.join("sweep.csv"));
    let groove: Vec<f64> = rows.iter().map(|r| num(r, "groove_center_deg")).collect();
    assert_eq!(groove, [0.0, 90.0]);
    let h: Vec<f64> = rows.iter().map(|r| num(r, "min_h_min_um")).collect();
    // Measured (8x64, 8° steps, 15w40_t): 2.64 µm with the groove at 0° against 2.29 µm at
    // 90°, where MB1 is critical; the worst film over all bearings gains less than MB1's
    // (6.1 against 1.7 µm on its own, session 13). Required: a clearly thicker worst film.
    assert!(
        h[0] > 1.08 * h[1],
        "groove at 0°: {} µm, at 90°: {} µm",
        h[0],
        h[1]
    );
    let svg = std::fs::read_to_string(out.join("sweep_maps.svg")).unwrap();
    assert!(svg.contains("groove_center (°)"), "axis label");
}

#[test]
fn a_sweep_on_coupled_loads_runs_the_crank_train_into_its_own_folder() {
    // The same 2 × 2 designs with `--load-model coupled` and no `--out`: the folder gets the
    // model's suffix (the determinate sweep's results stay), and every design's worst film
    // is lower than on determinate loads: the flexible crankshaft tilts the journals and
    // loads the end bearings' edges (at 1900 rpm by more than a micrometre).
    let (study, determinate) = unsharded();
    let dir = tmp("coupled");
    let o = Command::new(env!("CARGO_BIN_EXE_lubeopt"))
        .current_dir(&dir)
        .args(["sweep", s(study), "--load-model", "coupled"])
        .output()
        .unwrap();
    ok(o);
    let coupled = read_csv(&dir.join("results/tiny-coupled/sweep/sweep.csv"));
    let aligned = read_csv(&determinate.join("sweep.csv"));
    assert_eq!(coupled.len(), 4);
    let key = |r: &HashMap<String, String>| (r["clearance_um"].clone(), r["roughness_um"].clone());
    for c in &coupled {
        let d = aligned
            .iter()
            .find(|d| key(d) == key(c))
            .unwrap_or_else(|| panic!("{:?} not in the determinate sweep", key(c)));
        assert!(
            num(c, "min_h_min_um") < num(d, "min_h_min_um") - 1.0,
            "coupled {} µm against determinate {} µm at {:?}",
            c["min_h_min_um"],
            d["min_h_min_um"],
            key(c)
        );
    }
}
