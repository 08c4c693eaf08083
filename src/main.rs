//! The `lubeopt` command line: parses arguments, converts engineering units to SI, calls the
//! library, prints or writes results. No physics lives here.

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use lubeopt::film::{
    chart_point, solve_equilibrium, BearingGeometry, EdgeRelief, EquilibriumSettings, FilmError,
    FilmProblem, FilmSettings, FilmSolver, FilmViscosity, Grid, LoadTarget, Supply, SupplyFeature,
};
use lubeopt::oil::{database, ViscosityModel};
use lubeopt::surface::{effective_modulus_pa, AsperityModel, Contact, Roughness};
use std::f64::consts::PI;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "lubeopt",
    version,
    about = "Engine main-bearing lubrication and design optimization"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One bearing at steady state: a design-chart point (--l-over-d, --eccentricity) or a
    /// dimensional bearing under a load (--diameter-mm ... --load-n).
    Steady(Box<SteadyArgs>),
    /// One bearing under a load diagram over engine cycles until periodic (mass-conserving
    /// transient film, quasi-static journal).
    Transient(Box<TransientArgs>),
    /// Main-bearing load diagrams of the representative six-cylinder engine, statically
    /// determinate split (each throw's force halved between its neighbouring bearings).
    Loads(LoadsArgs),
    /// Simulates a study (TOML): one operating condition (--condition) or all conditions ×
    /// oil cases, every main bearing to a periodic cycle, and writes tables and plots.
    Run(RunArgs),
    /// Optimizes the main-bearing design of a study (NSGA-II over its `[optimize]` design
    /// space; without a study file the embedded `default` study): evaluations.csv (resumable
    /// archive), pareto.csv, pareto.svg and report.md under results/<study>/.
    Optimize(OptimizeArgs),
    /// Trade-off sweep of a study's `[sweep]` design of experiments (full factorial or Latin
    /// hypercube over `[optimize]` variables; without a study file the embedded `default`
    /// study) at the exploration fidelity, designs in parallel, through a resumable archive:
    /// evaluations.csv, or evaluations.shard-K-of-N.csv with --shard K/N. Unsharded, it also
    /// writes sweep.csv (one row per design) and sweep_maps.svg (friction power and worst-case
    /// h_min over the two map variables, feasible region outlined) under results/<study>/sweep/.
    /// After `lubeopt merge DIR`, `lubeopt sweep STUDY --out DIR` writes them from the merged
    /// archive without simulating anything again.
    Sweep(SweepArgs),
    /// Merges the shard archives of a sweep folder: every evaluations.shard-K-of-N.csv in DIR
    /// (and an existing DIR/evaluations.csv, kept first) into DIR/evaluations.csv, written
    /// atomically; reports duplicate and conflicting rows and missing shards.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Study file with [optimize] and [sweep] sections; the embedded default study when absent.
    study: Option<std::path::PathBuf>,
    /// Run only shard K of N (1 <= K <= N) of the designs (design i belongs to shard
    /// i mod N + 1), archived in evaluations.shard-K-of-N.csv; merge the shards with
    /// `lubeopt merge DIR`.
    #[arg(long, value_name = "K/N")]
    shard: Option<lubeopt::study::sweep::Shard>,
    /// Output folder (default results/<study>/sweep/).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Most designs to simulate in this run (the others wait for the next run).
    #[arg(long)]
    max_evaluations: Option<usize>,
    /// Seed of the Latin hypercube (overrides the study's; no effect on a full factorial).
    #[arg(long)]
    seed: Option<u64>,
    /// Override the study's main-bearing load model for every design: `determinate` or
    /// `coupled`. When it changes the study's, the default output folder is
    /// results/<study>-<model>/sweep/.
    #[arg(long, value_enum)]
    load_model: Option<LoadModelArg>,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Sweep folder holding evaluations.shard-K-of-N.csv files (copied together from the
    /// machines that ran them); the result is DIR/evaluations.csv.
    dir: std::path::PathBuf,
}

#[derive(clap::Args)]
struct OptimizeArgs {
    /// Study file with an [optimize] section; the embedded default study when absent.
    study: Option<std::path::PathBuf>,
    /// Most evaluations (overrides population × generations).
    #[arg(long)]
    max_evaluations: Option<usize>,
    /// Seed of the optimizer.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder (default results/<study>/).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Re-evaluate this many front designs at the study's own (full) numerics (default: the
    /// study's `[optimize] confirm`).
    #[arg(long)]
    confirm: Option<usize>,
    /// Override the study's main-bearing load model for every evaluation: `determinate` or
    /// `coupled` (the flexible crankshaft on the seven films). When it changes the study's, the
    /// default output folder is results/<study>-<model>/.
    #[arg(long, value_enum)]
    load_model: Option<LoadModelArg>,
    /// Override the front's objective against friction: `min-h-min` (the worst film) or
    /// `asperity-energy` (the wear proxy). When it changes the study's, the default output
    /// folder gets `-wear` or `-h-min` appended (an archive holds one pair of objectives).
    #[arg(long, value_enum)]
    second_objective: Option<SecondObjectiveArg>,
}

/// Applies a `--load-model` override to `study`; when it changes the study's model, the
/// suffix of its default output folder (`-coupled`, `-determinate`), so that such a run never
/// replaces the study's own results.
fn override_load_model(
    study: &mut lubeopt::study::Study,
    m: Option<LoadModelArg>,
) -> Option<&'static str> {
    let model = load_model(m?);
    if model == study.numerics.load_model {
        return None;
    }
    study.numerics.load_model = model;
    Some(match model {
        lubeopt::study::LoadModel::Determinate => "-determinate",
        lubeopt::study::LoadModel::Coupled => "-coupled",
    })
}

/// The study's load model of a `--load-model` value.
fn load_model(m: LoadModelArg) -> lubeopt::study::LoadModel {
    match m {
        LoadModelArg::Determinate => lubeopt::study::LoadModel::Determinate,
        LoadModelArg::Coupled => lubeopt::study::LoadModel::Coupled,
    }
}

/// `--second-objective` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SecondObjectiveArg {
    /// The worst cycle minimum film, maximised.
    MinHMin,
    /// The endurance-weighted asperity friction energy (wear proxy), minimised.
    AsperityEnergy,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Study file (TOML); without it the embedded default engine study.
    study: Option<std::path::PathBuf>,
    /// Operating condition to run (by name); all conditions when absent.
    #[arg(long)]
    condition: Option<String>,
    /// Oil case to run (by name); all cases of the study when absent.
    #[arg(long)]
    case: Option<String>,
    /// Output folder (default results/<study>/ or results/<study>/<condition>/).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Override the study's grid, AXIALxCIRCUMFERENTIAL.
    #[arg(long)]
    grid: Option<String>,
    /// Override the study's crank-angle step, degrees.
    #[arg(long)]
    step_deg: Option<f64>,
    /// Override the most cycles per bearing.
    #[arg(long)]
    max_cycles: Option<usize>,
    /// Override the study's main-bearing load model: `determinate` (each throw's force split
    /// between its two bearings) or `coupled` (the flexible crankshaft on the seven films).
    #[arg(long, value_enum)]
    load_model: Option<LoadModelArg>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output format of the summary on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// `--load-model` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum LoadModelArg {
    /// Statically determinate split.
    Determinate,
    /// Flexible crankshaft on the seven films.
    Coupled,
}

#[derive(clap::Args)]
struct LoadsArgs {
    /// Engine speed, rpm.
    #[arg(long, default_value_t = 1900.0)]
    speed_rpm: f64,
    /// Peak cylinder pressure (gauge), MPa.
    #[arg(long, default_value_t = 25.0)]
    peak_mpa: f64,
    /// Closed-cycle IMEP, MPa.
    #[arg(long, default_value_t = 2.4)]
    imep_mpa: f64,
    /// Crank-angle step of the diagrams, degrees.
    #[arg(long, default_value_t = 2.0)]
    step_deg: f64,
    /// Output folder: mb1.csv … mb7.csv (crank_angle_deg, fx_n, fy_n) and loads.svg.
    #[arg(long)]
    out: std::path::PathBuf,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Format {
    Table,
    Json,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct SteadyArgs {
    /// Design-chart mode: width over diameter.
    #[arg(long)]
    l_over_d: Option<f64>,
    /// Design-chart mode: eccentricity ratio ε in (0, 1).
    #[arg(long)]
    eccentricity: Option<f64>,
    /// Load magnitude (the force the journal puts on the film), N.
    #[arg(long)]
    load_n: Option<f64>,
    /// Direction of the load in the bearing frame, degrees from +x towards +y (270 = −y).
    #[arg(long, default_value_t = 270.0)]
    load_angle_deg: f64,
    #[command(flatten)]
    bearing: BearingArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct TransientArgs {
    /// Load diagram CSV: crank_angle_deg, fx_n, fy_n (optional mx_nm, my_nm), bearing frame,
    /// the force the journal puts on the film; the journal turns twice per 720° CA.
    #[arg(long)]
    load_diagram: std::path::PathBuf,
    /// Output folder (steps.csv, summary.json, orbit.svg, h_min.svg).
    #[arg(long)]
    out: std::path::PathBuf,
    /// Crank-angle step, degrees (must divide 720).
    #[arg(long, default_value_t = 1.0)]
    step_deg: f64,
    /// Most cycles to run before giving up on periodicity.
    #[arg(long, default_value_t = 12)]
    max_cycles: usize,
    /// Periodicity tolerance (journal position at cycle start, fraction of clearance).
    #[arg(long, default_value_t = 1e-3)]
    periodicity: f64,
    /// Journal mass, kg (0 = quasi-static force balance).
    #[arg(long, default_value_t = 0.0)]
    journal_mass_kg: f64,
    #[command(flatten)]
    bearing: BearingArgs,
    /// Output format of the summary on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// The bearing, oil, surface, supply and grid of a dimensional film (shared by commands).
#[derive(clap::Args)]
struct BearingArgs {
    /// Journal diameter, mm.
    #[arg(long)]
    diameter_mm: Option<f64>,
    /// Bearing width, mm.
    #[arg(long)]
    length_mm: Option<f64>,
    /// Radial clearance, µm.
    #[arg(long)]
    clearance_um: Option<f64>,
    /// Journal speed, rpm.
    #[arg(long)]
    speed_rpm: Option<f64>,
    /// Isoviscous film: dynamic viscosity, Pa·s.
    #[arg(long, conflicts_with = "oil")]
    viscosity_pas: Option<f64>,
    /// Oil from the database (e.g. "SAE 0W20"); needs --temperature-c.
    #[arg(long)]
    oil: Option<String>,
    /// Effective film temperature, °C (with --oil).
    #[arg(long)]
    temperature_c: Option<f64>,
    /// Viscosity model with --oil: t = η(T), tp = η(T,p), tps = η(T,p,γ̇).
    #[arg(long, default_value = "t")]
    viscosity_model: String,
    /// Composite RMS roughness σ, µm (split equally between journal and shell).
    #[arg(long)]
    roughness_um: Option<f64>,
    /// Journal Rq, µm (with --rq-shell-um, instead of --roughness-um).
    #[arg(long, requires = "rq_shell_um", conflicts_with = "roughness_um")]
    rq_journal_um: Option<f64>,
    /// Shell Rq, µm.
    #[arg(long, requires = "rq_journal_um")]
    rq_shell_um: Option<f64>,
    /// Asperity contact model: exact Greenwood–Tripp or the paper's fit.
    #[arg(long, default_value = "exact")]
    asperity_model: String,
    /// Grid, AXIALxCIRCUMFERENTIAL cells.
    #[arg(long, default_value = "24x240")]
    grid: String,
    /// Axial supply groove: CENTER,WIDTH in degrees (bearing frame). Default: the design-chart
    /// feed line at the maximum film thickness, at ambient pressure.
    #[arg(long)]
    supply_groove_deg: Option<String>,
    /// Supply gauge pressure, bar (default: 0 for steady, 3 for transient runs).
    #[arg(long)]
    supply_pressure_bar: Option<f64>,
    /// Journal Young's modulus, GPa.
    #[arg(long, default_value_t = 210.0)]
    e_journal_gpa: f64,
    /// Journal Poisson ratio.
    #[arg(long, default_value_t = 0.30)]
    nu_journal: f64,
    /// Shell lining Young's modulus, GPa.
    #[arg(long, default_value_t = 90.0)]
    e_shell_gpa: f64,
    /// Shell lining Poisson ratio.
    #[arg(long, default_value_t = 0.33)]
    nu_shell: f64,
    /// Edge relief of the shell bore: depth at each edge, µm (parabolic over
    /// --edge-relief-width-mm). Default: a plain cylindrical bore.
    #[arg(long, requires = "edge_relief_width_mm")]
    edge_relief_um: Option<f64>,
    /// Axial width of the edge relief zone at each edge, mm.
    #[arg(long, requires = "edge_relief_um")]
    edge_relief_width_mm: Option<f64>,
}

/// A user-input error: printed as one line, exit code 2.
#[derive(Debug)]
struct InputError(String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

fn bad(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Steady(args) => steady(&args),
        Command::Transient(args) => transient(&args),
        Command::Loads(args) => loads(&args),
        Command::Run(args) => run_study(&args),
        Command::Optimize(args) => optimize_study(&args),
        Command::Sweep(args) => sweep_study(&args),
        Command::Merge(args) => merge_archives(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(ie) = e.downcast_ref::<InputError>() {
                eprintln!("error: {ie}");
                ExitCode::from(2)
            } else {
                eprintln!("error: {e:#}");
                ExitCode::from(1)
            }
        }
    }
}

fn require(name: &str, v: Option<f64>, allowed: &str) -> Result<f64> {
    match v {
        None => Err(bad(format!(
            "--{name} is required in dimensional mode ({allowed})"
        ))),
        Some(x) if !x.is_finite() || x <= 0.0 => {
            Err(bad(format!("--{name} = {x}: allowed {allowed}")))
        }
        Some(x) => Ok(x),
    }
}

fn parse_grid(s: &str) -> Result<Grid> {
    let parts: Vec<&str> = s.split(['x', 'X']).collect();
    let err = || {
        bad(format!(
            "--grid = {s}: expected AXIALxCIRCUMFERENTIAL with at least {}x{} cells, e.g. 24x240",
            Grid::MIN_AXIAL,
            Grid::MIN_CIRC
        ))
    };
    if parts.len() != 2 {
        return Err(err());
    }
    let nz: usize = parts[0].trim().parse().map_err(|_| err())?;
    let nc: usize = parts[1].trim().parse().map_err(|_| err())?;
    if nz < Grid::MIN_AXIAL || nc < Grid::MIN_CIRC || nz * nc > 4_000_000 {
        return Err(err());
    }
    Ok(Grid {
        n_axial: nz,
        n_circ: nc,
    })
}

fn film_error_to_input(e: FilmError) -> anyhow::Error {
    match e {
        FilmError::InvalidInput {
            field,
            value,
            allowed,
        } => bad(format!("{field} = {value}: allowed {allowed}")),
        other => other.into(),
    }
}

fn steady(a: &SteadyArgs) -> Result<()> {
    if a.l_over_d.is_some() || a.eccentricity.is_some() {
        let grid = parse_grid(&a.bearing.grid)?;
        return steady_chart(a, grid);
    }
    steady_dimensional(a)
}

fn steady_chart(a: &SteadyArgs, grid: Grid) -> Result<()> {
    let ld = a
        .l_over_d
        .ok_or_else(|| bad("--l-over-d is required with --eccentricity (allowed > 0)"))?;
    let eps = a
        .eccentricity
        .ok_or_else(|| bad("--eccentricity is required with --l-over-d (allowed 0 < ε < 1)"))?;
    if !(ld.is_finite() && ld > 0.0 && ld <= 20.0) {
        return Err(bad(format!("--l-over-d = {ld}: allowed 0 < L/D <= 20")));
    }
    if !(eps.is_finite() && eps > 0.0 && eps < 1.0) {
        return Err(bad(format!("--eccentricity = {eps}: allowed 0 < ε < 1")));
    }
    let p = chart_point(ld, eps, grid).map_err(film_error_to_input)?;
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&p)?),
        Format::Table => {
            println!("design-chart point, L/D = {ld}, ε = {eps} (smooth, isoviscous, rigid, aligned, 360°, JFO cavitation)");
            println!("  Sommerfeld number S      {:>12.5}", p.sommerfeld);
            println!("  attitude angle, deg      {:>12.3}", p.attitude_deg);
            println!("  (r/c) f, full film       {:>12.4}", p.friction_variable);
            println!(
                "  (r/c) f, oil film only   {:>12.4}",
                p.friction_variable_film
            );
            println!("  Q/(r c N L)              {:>12.4}", p.flow_variable);
            println!("  Qs/Q                     {:>12.4}", p.side_flow_ratio);
            println!("  P/p_max                  {:>12.4}", p.p_ratio);
            println!("  h_min/c                  {:>12.4}", p.h_min_over_c);
            println!("  iterations               {:>12}", p.iterations);
            println!("  solve time, ms           {:>12.2}", p.solve_ms);
        }
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct SteadyReport {
    eccentricity: f64,
    attitude_deg: f64,
    h_min_um: f64,
    p_max_mpa: f64,
    friction_torque_nm: f64,
    hydraulic_power_w: f64,
    asperity_power_w: f64,
    contact_ratio: f64,
    flow_lpm: f64,
    iterations: usize,
    solve_ms: f64,
}

/// Builds the film problem from the shared bearing arguments (engineering units → SI).
fn build_problem(
    a: &BearingArgs,
    default_supply: SupplyFeature,
    default_bar: f64,
) -> Result<FilmProblem> {
    let grid = parse_grid(&a.grid)?;
    let d = require("diameter-mm", a.diameter_mm, "> 0 mm")? * 1e-3;
    let l = require("length-mm", a.length_mm, "> 0 mm")? * 1e-3;
    let c = require("clearance-um", a.clearance_um, "> 0 µm")? * 1e-6;
    let rpm = require("speed-rpm", a.speed_rpm, "> 0 rpm")?;
    if c >= 0.05 * d {
        return Err(bad(format!(
            "--clearance-um = {}: allowed below {} µm (c ≪ R for a thin film)",
            c * 1e6,
            0.05 * d * 1e6
        )));
    }
    let model: ViscosityModel = a.viscosity_model.parse().map_err(|_| {
        bad(format!(
            "--viscosity-model = {}: allowed t, tp, tps",
            a.viscosity_model
        ))
    })?;
    let viscosity = match (&a.viscosity_pas, &a.oil) {
        (Some(eta), None) => {
            if !(eta.is_finite() && *eta > 0.0 && *eta < 10.0) {
                return Err(bad(format!(
                    "--viscosity-pas = {eta}: allowed 0 < η < 10 Pa·s"
                )));
            }
            FilmViscosity::isoviscous(*eta)
        }
        (None, Some(name)) => {
            let oil = database()
                .get(name)
                .map_err(|e| bad(format!("--oil: {e}")))?;
            let t = a.temperature_c.ok_or_else(|| {
                bad("--temperature-c is required with --oil (allowed -30 to 200 °C)")
            })?;
            if !(t.is_finite() && (-30.0..=200.0).contains(&t)) {
                return Err(bad(format!("--temperature-c = {t}: allowed -30 to 200 °C")));
            }
            oil.film_viscosity(model, t)
        }
        _ => {
            return Err(bad(
                "give the lubricant: --viscosity-pas ETA or --oil NAME --temperature-c T",
            ))
        }
    };
    let roughness = match (a.roughness_um, a.rq_journal_um, a.rq_shell_um) {
        (Some(s), _, _) => {
            if !(s.is_finite() && s >= 0.0 && s * 1e-6 < 0.5 * c) {
                return Err(bad(format!(
                    "--roughness-um = {s}: allowed 0 <= σ < {} µm (half the clearance)",
                    0.5 * c * 1e6
                )));
            }
            Roughness::composite(s * 1e-6)
        }
        (None, Some(j), Some(sh)) => {
            for (name, v) in [("rq-journal-um", j), ("rq-shell-um", sh)] {
                if !(v.is_finite() && v >= 0.0 && v * 1e-6 < 0.5 * c) {
                    return Err(bad(format!(
                        "--{name} = {v}: allowed 0 <= Rq < {} µm",
                        0.5 * c * 1e6
                    )));
                }
            }
            Roughness {
                rq_journal_m: j * 1e-6,
                rq_shell_m: sh * 1e-6,
                gamma: 1.0,
            }
        }
        _ => Roughness::smooth(),
    };
    for (name, e) in [
        ("e-journal-gpa", a.e_journal_gpa),
        ("e-shell-gpa", a.e_shell_gpa),
    ] {
        if !(e.is_finite() && e > 0.0 && e < 1000.0) {
            return Err(bad(format!("--{name} = {e}: allowed 0 < E < 1000 GPa")));
        }
    }
    for (name, nu) in [("nu-journal", a.nu_journal), ("nu-shell", a.nu_shell)] {
        if !(nu.is_finite() && (0.0..0.5).contains(&nu)) {
            return Err(bad(format!("--{name} = {nu}: allowed 0 <= ν < 0.5")));
        }
    }
    let asperity = match a.asperity_model.as_str() {
        "exact" => AsperityModel::Exact,
        "paper_fit" | "paper-fit" | "fit" => AsperityModel::PaperFit,
        other => {
            return Err(bad(format!(
                "--asperity-model = {other}: allowed exact, paper_fit"
            )))
        }
    };
    let supply_bar = a.supply_pressure_bar.unwrap_or(default_bar);
    if !(supply_bar.is_finite() && (0.0..1000.0).contains(&supply_bar)) {
        return Err(bad(format!(
            "--supply-pressure-bar = {supply_bar}: allowed 0 to 1000 bar"
        )));
    }
    let supply_feature = match &a.supply_groove_deg {
        None => default_supply,
        Some(s) => {
            let v: Vec<f64> = s
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    bad(format!(
                        "--supply-groove-deg = {s}: expected CENTER,WIDTH in degrees"
                    ))
                })?;
            if v.len() != 2 || !(v[1] > 0.0 && v[1] < 180.0) || !v[0].is_finite() {
                return Err(bad(format!(
                    "--supply-groove-deg = {s}: expected CENTER,WIDTH with 0 < WIDTH < 180 degrees"
                )));
            }
            SupplyFeature::AxialGroove {
                center_rad: v[0].to_radians(),
                width_rad: v[1].to_radians(),
            }
        }
    };
    let edge_relief = match (a.edge_relief_um, a.edge_relief_width_mm) {
        (Some(depth), Some(width)) => {
            let depth_max = (c * 1e6).max(50.0);
            if !(depth.is_finite() && (0.0..=depth_max).contains(&depth)) {
                return Err(bad(format!(
                    "--edge-relief-um = {depth}: allowed 0 to {depth_max} µm (the clearance or 50 µm)"
                )));
            }
            let width_max = 0.25 * l * 1e3;
            if !(width.is_finite() && (0.0..=width_max).contains(&width)) {
                return Err(bad(format!(
                    "--edge-relief-width-mm = {width}: allowed 0 to {width_max} mm (a quarter of the width)"
                )));
            }
            EdgeRelief {
                depth_m: depth * 1e-6,
                width_m: width * 1e-3,
            }
        }
        _ => EdgeRelief::NONE,
    };
    let e_star = effective_modulus_pa(
        a.e_journal_gpa * 1e9,
        a.nu_journal,
        a.e_shell_gpa * 1e9,
        a.nu_shell,
    );
    let problem = FilmProblem {
        geometry: BearingGeometry {
            radius_m: 0.5 * d,
            length_m: l,
            clearance_m: c,
            edge_relief,
        },
        grid,
        supply: vec![Supply {
            feature: supply_feature,
            pressure_pa: supply_bar * 1e5,
        }],
        roughness,
        contact: Contact::new(asperity, e_star),
        viscosity,
        speed_rad_s: rpm * 2.0 * PI / 60.0,
        compliance: None,
        fe_compliance: None,
    };
    Ok(problem)
}

fn steady_dimensional(a: &SteadyArgs) -> Result<()> {
    let w = require("load-n", a.load_n, "> 0 N")?;
    let problem = build_problem(&a.bearing, SupplyFeature::MaxFilmLine, 0.0)?;
    let (d, rpm) = (
        2.0 * problem.geometry.radius_m,
        problem.speed_rad_s * 30.0 / PI,
    );
    let _ = d;
    let mut solver =
        FilmSolver::with_problem(problem, FilmSettings::default()).map_err(film_error_to_input)?;
    let dir = a.load_angle_deg.to_radians();
    let load = LoadTarget {
        force_n: [w * dir.cos(), w * dir.sin()],
    };
    let start = Instant::now();
    let eq = match solve_equilibrium(&mut solver, load, None, EquilibriumSettings::default()) {
        Ok(eq) => eq,
        Err(FilmError::LoadNotCarried {
            capacity_n,
            eps_max,
            ..
        }) => {
            let how = if eps_max > 1.0 {
                format!(
                    "the film and the asperity contact together carry about {capacity_n:.0} N \
                     at ε = {eps_max:.4}, 2σ into the asperities, the deepest approach the \
                     contact model admits"
                )
            } else {
                format!(
                    "allowed below about {capacity_n:.0} N (the load at ε = {eps_max}), or give \
                     --roughness-um for mixed lubrication"
                )
            };
            return Err(bad(format!(
                "--load-n = {w}: the film cannot carry this load at these conditions; {how}"
            )));
        }
        Err(e) => return Err(film_error_to_input(e)),
    };
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let s = &eq.solution;
    let rep = SteadyReport {
        eccentricity: eq.eccentricity_ratio,
        attitude_deg: eq.attitude_rad.to_degrees(),
        h_min_um: s.h_min_m * 1e6,
        p_max_mpa: s.p_max_pa * 1e-6,
        friction_torque_nm: s.hydraulic_torque_nm + s.asperity_torque_nm,
        hydraulic_power_w: s.hydraulic_power_w,
        asperity_power_w: s.asperity_power_w,
        contact_ratio: s.contact_ratio,
        flow_lpm: s.supply_flow_m3_s * 60e3,
        iterations: eq.factorizations,
        solve_ms,
    };
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&rep)?),
        Format::Table => {
            println!(
                "steady bearing: D = {} mm, L = {} mm, c = {} µm, {} rpm, W = {} N",
                a.bearing.diameter_mm.unwrap_or_default(),
                a.bearing.length_mm.unwrap_or_default(),
                a.bearing.clearance_um.unwrap_or_default(),
                rpm,
                w
            );
            println!("  eccentricity ratio        {:>12.5}", rep.eccentricity);
            println!("  attitude angle, deg       {:>12.3}", rep.attitude_deg);
            println!("  h_min, µm                 {:>12.4}", rep.h_min_um);
            println!("  p_max, MPa                {:>12.4}", rep.p_max_mpa);
            println!(
                "  friction torque, N·m      {:>12.5}",
                rep.friction_torque_nm
            );
            println!(
                "  hydraulic power, W        {:>12.3}",
                rep.hydraulic_power_w
            );
            println!("  asperity power, W         {:>12.4}", rep.asperity_power_w);
            println!("  contact ratio             {:>12.4}", rep.contact_ratio);
            println!("  oil flow, L/min           {:>12.4}", rep.flow_lpm);
            println!("  factorizations            {:>12}", rep.iterations);
            println!("  solve time, ms            {:>12.2}", rep.solve_ms);
        }
    }
    Ok(())
}

/// The transient summary printed with `--format json` (and written to summary.json).
#[derive(serde::Serialize)]
struct TransientReport {
    cycles: usize,
    periodicity_residual: f64,
    min_h_min_um: f64,
    min_h_min_crank_deg: f64,
    max_p_max_mpa: f64,
    mean_hydraulic_power_w: f64,
    mean_asperity_power_w: f64,
    asperity_energy_j_per_cycle: f64,
    mass_balance_error: f64,
    wall_s: f64,
}

/// One row of steps.csv (engineering units in the header).
#[derive(serde::Serialize)]
struct StepRow {
    crank_angle_deg: f64,
    load_x_n: f64,
    load_y_n: f64,
    ecc_x_um: f64,
    ecc_y_um: f64,
    h_min_um: f64,
    h_min_angle_deg: f64,
    p_max_mpa: f64,
    asperity_force_n: f64,
    hydraulic_power_w: f64,
    asperity_power_w: f64,
    contact_ratio: f64,
    supply_flow_lpm: f64,
    edge_flow_lpm: f64,
    tilt_x_urad: f64,
    tilt_y_urad: f64,
    moment_x_nm: f64,
    moment_y_nm: f64,
    h_min_z_mm: f64,
}

fn transient(a: &TransientArgs) -> Result<()> {
    use lubeopt::cycle::{run_cycles, CycleSettings, LoadDiagram};
    use lubeopt::output::{line_plot, orbit_plot, Series, StagedOutput};
    if !(a.journal_mass_kg.is_finite() && (0.0..1e4).contains(&a.journal_mass_kg)) {
        return Err(bad(format!(
            "--journal-mass-kg = {}: allowed 0 (quasi-static) to 10000 kg",
            a.journal_mass_kg
        )));
    }
    check_step_deg(a.step_deg)?;
    if !(1..=1000).contains(&a.max_cycles) {
        return Err(bad(format!(
            "--max-cycles = {}: allowed 1 to 1000",
            a.max_cycles
        )));
    }
    if !(a.periodicity > 0.0 && a.periodicity < 1.0) {
        return Err(bad(format!(
            "--periodicity = {}: allowed 0 < tol < 1",
            a.periodicity
        )));
    }
    let diagram =
        LoadDiagram::from_csv(&a.load_diagram).map_err(|e| bad(format!("--load-diagram: {e}")))?;
    // A feed that follows the film has no meaning under a moving load: default to an axial
    // groove 5° wide at the top (θ = 90°) at 3 bar.
    let default_feed = SupplyFeature::AxialGroove {
        center_rad: PI / 2.0,
        width_rad: 5f64.to_radians(),
    };
    let problem = build_problem(&a.bearing, default_feed, 3.0)?;
    let c_um = problem.geometry.clearance_m * 1e6;
    let mut solver =
        FilmSolver::with_problem(problem, FilmSettings::default()).map_err(film_error_to_input)?;
    let mut stage = StagedOutput::new(&a.out)?;
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} cycles {bar:40} {percent:>3}% (of the most cycles) elapsed {elapsed} left ≤ {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if a.format == Format::Json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let settings = CycleSettings {
        step_deg: a.step_deg,
        max_cycles: a.max_cycles,
        periodicity_tolerance: a.periodicity,
        journal_mass_kg: a.journal_mass_kg,
        ..Default::default()
    };
    // On a worker of a pool, so that the film's factorizations can share the second core
    // (the position derivatives are written beside them).
    let res = thread_pool(None)?.install(|| {
        run_cycles(&mut solver, &diagram, settings, |f| {
            bar.set_position((f * 1000.0) as u64)
        })
    })?;
    bar.finish_and_clear();
    let s = &res.summary;
    let report = TransientReport {
        cycles: s.cycles,
        periodicity_residual: s.periodicity_residual,
        min_h_min_um: s.min_h_min_m * 1e6,
        min_h_min_crank_deg: s.min_h_min_crank_deg,
        max_p_max_mpa: s.max_p_max_pa * 1e-6,
        mean_hydraulic_power_w: s.mean_hydraulic_power_w,
        mean_asperity_power_w: s.mean_asperity_power_w,
        asperity_energy_j_per_cycle: s.asperity_energy_j_per_cycle,
        mass_balance_error: s.mass_balance_error,
        wall_s: s.wall_s,
    };
    let rows: Vec<StepRow> = res
        .steps
        .iter()
        .map(|r| StepRow {
            crank_angle_deg: r.crank_angle_deg,
            load_x_n: r.load_n[0],
            load_y_n: r.load_n[1],
            ecc_x_um: r.eccentricity_m[0] * 1e6,
            ecc_y_um: r.eccentricity_m[1] * 1e6,
            h_min_um: r.h_min_m * 1e6,
            h_min_angle_deg: r.h_min_angle_deg,
            p_max_mpa: r.p_max_pa * 1e-6,
            asperity_force_n: r.asperity_force_n,
            hydraulic_power_w: r.hydraulic_power_w,
            asperity_power_w: r.asperity_power_w,
            contact_ratio: r.contact_ratio,
            supply_flow_lpm: r.supply_flow_m3_s * 60e3,
            edge_flow_lpm: r.edge_flow_m3_s * 60e3,
            tilt_x_urad: r.tilt[0] * 1e6,
            tilt_y_urad: r.tilt[1] * 1e6,
            moment_x_nm: r.moment_nm[0],
            moment_y_nm: r.moment_nm[1],
            h_min_z_mm: r.h_min_z_m * 1e3,
        })
        .collect();
    stage.write_csv("steps.csv", &rows)?;
    stage.write(
        "summary.json",
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;
    let orbit: Vec<(f64, f64)> = rows.iter().map(|r| (r.ecc_x_um, r.ecc_y_um)).collect();
    let p = stage.path("orbit.svg");
    orbit_plot(&p, "Journal orbit over the last cycle", &orbit, c_um)?;
    let h: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.crank_angle_deg, r.h_min_um))
        .collect();
    let p = stage.path("h_min.svg");
    line_plot(
        &p,
        "Minimum film thickness over the last cycle",
        "crank angle (deg)",
        "h_min (µm)",
        &[Series {
            label: "h_min".into(),
            points: h,
        }],
    )?;
    let dir = stage.commit()?;
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&report)?),
        Format::Table => {
            println!(
                "transient bearing: {} cycles (periodic: {}, residual {:.2e}), results in {}",
                report.cycles,
                res.periodic,
                report.periodicity_residual,
                dir.display()
            );
            println!(
                "  min h_min, µm             {:>12.4} at {:.1}° CA",
                report.min_h_min_um, report.min_h_min_crank_deg
            );
            println!("  max p_max, MPa            {:>12.3}", report.max_p_max_mpa);
            println!(
                "  mean hydraulic power, W   {:>12.3}",
                report.mean_hydraulic_power_w
            );
            println!(
                "  mean asperity power, W    {:>12.4}",
                report.mean_asperity_power_w
            );
            println!(
                "  asperity energy, J/cycle  {:>12.5}",
                report.asperity_energy_j_per_cycle
            );
            println!(
                "  mass balance error        {:>12.2e}",
                report.mass_balance_error
            );
            println!("  wall time, s              {:>12.2}", report.wall_s);
            // The work of a step, for choosing grids and steps (BENCHMARKS.md).
            let steps = res.steps.len().max(1) as f64;
            println!(
                "  last cycle: {} steps, per step {:.2} Newton iterations and {:.2} factorizations{}",
                res.steps.len(),
                res.summary.newton_iterations as f64 / steps,
                res.summary.factorizations as f64 / steps,
                match res.summary.fallback_steps {
                    0 => String::new(),
                    k => format!(", {k} steps by the nested position Newton"),
                }
            );
        }
    }
    if !res.periodic {
        eprintln!(
            "warning: not periodic after {} cycles (residual {:.2e} > {:.1e}); results are of the last cycle",
            report.cycles, report.periodicity_residual, a.periodicity
        );
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct LoadRow {
    crank_angle_deg: f64,
    fx_n: f64,
    fy_n: f64,
}

fn loads(a: &LoadsArgs) -> Result<()> {
    use lubeopt::engine::{determinate_bearing_loads, Engine, SyntheticPressure};
    use lubeopt::output::{line_plot, Series, StagedOutput};
    if !(a.speed_rpm.is_finite() && (100.0..=5000.0).contains(&a.speed_rpm)) {
        return Err(bad(format!(
            "--speed-rpm = {}: allowed 100 to 5000 rpm",
            a.speed_rpm
        )));
    }
    check_step_deg(a.step_deg)?;
    let engine = Engine::representative_six();
    let pressure = SyntheticPressure::default()
        .calibrated_to(&engine, a.peak_mpa * 1e6, a.imep_mpa * 1e6)
        .map_err(|e| {
            bad(format!(
                "--peak-mpa {} / --imep-mpa {}: {e}",
                a.peak_mpa, a.imep_mpa
            ))
        })?;
    let trace = pressure.trace(&engine, 0.5);
    let omega = a.speed_rpm * PI / 30.0;
    let diagrams = determinate_bearing_loads(&engine, omega, |_, deg| trace.at(deg), a.step_deg);
    let mut stage = StagedOutput::new(&a.out)?;
    let mut series = Vec::new();
    for (j, d) in diagrams.iter().enumerate() {
        let rows: Vec<LoadRow> = d
            .crank_deg
            .iter()
            .zip(&d.force_n)
            .map(|(&c, f)| LoadRow {
                crank_angle_deg: c,
                fx_n: f[0],
                fy_n: f[1],
            })
            .collect();
        stage.write_csv(&format!("mb{}.csv", j + 1), &rows)?;
        series.push(Series {
            label: format!("MB{}", j + 1),
            points: d
                .crank_deg
                .iter()
                .zip(&d.force_n)
                .map(|(&c, f)| (c, f[0].hypot(f[1]) * 1e-3))
                .collect(),
        });
    }
    let p = stage.path("loads.svg");
    line_plot(
        &p,
        "Main-bearing load magnitude (statically determinate)",
        "crank angle of cylinder 1 (deg)",
        "load (kN)",
        &series,
    )?;
    let dir = stage.commit()?;
    println!(
        "wrote mb1.csv … mb{}.csv and loads.svg to {} (peak {:.1} MPa, IMEP {:.2} MPa, {} rpm; counterweights neglected)",
        diagrams.len(),
        dir.display(),
        a.peak_mpa,
        pressure.imep_pa(&engine) * 1e-6,
        a.speed_rpm
    );
    Ok(())
}

/// A crank-angle step must be in (0, 10] degrees and divide the 720° cycle.
fn check_step_deg(step: f64) -> Result<()> {
    if step > 0.0 && step <= 10.0 && ((720.0 / step).round() * step - 720.0).abs() < 1e-9 {
        Ok(())
    } else {
        Err(bad(format!(
            "--step-deg = {step}: allowed (0, 10] dividing 720"
        )))
    }
}

fn run_study(a: &RunArgs) -> Result<()> {
    use lubeopt::output::StagedOutput;
    use lubeopt::study::run::{run_condition, ConditionRun, RunSettings};
    use lubeopt::study::write::{
        condition_summary, endurance_of, write_condition, write_study_tables,
    };
    use lubeopt::study::{parse_grid, DesignOverrides, Study, DEFAULT_ENGINE_STUDY};
    let mut study = match &a.study {
        Some(p) => Study::load(p).map_err(|e| bad(e.to_string()))?,
        None => Study::parse(
            DEFAULT_ENGINE_STUDY,
            std::path::Path::new("studies/default-engine.toml (embedded)"),
        )
        .map_err(|e| bad(e.to_string()))?,
    };
    if let Some(m) = a.load_model {
        study.numerics.load_model = load_model(m);
    }
    let mut settings = RunSettings::of(&study);
    if let Some(g) = &a.grid {
        settings.grid = parse_grid(g).map_err(|m| bad(format!("--grid = {g}: allowed {m}")))?;
    }
    if let Some(s) = a.step_deg {
        check_step_deg(s)?;
        settings.step_deg = s;
    }
    if let Some(m) = a.max_cycles {
        if !(1..=100).contains(&m) {
            return Err(bad(format!("--max-cycles = {m}: allowed 1 to 100")));
        }
        settings.max_cycles = m;
    }
    if let Some(t) = a.threads {
        if !(1..=256).contains(&t) {
            return Err(bad(format!("--threads = {t}: allowed 1 to 256")));
        }
    }
    let conditions: Vec<_> = match &a.condition {
        Some(name) => vec![study
            .condition(name)
            .map_err(|e| bad(e.to_string()))?
            .clone()],
        None => study.conditions.clone(),
    };
    let cases: Vec<_> = match &a.case {
        Some(name) => vec![study
            .cases
            .iter()
            .find(|c| &c.name == name)
            .cloned()
            .ok_or_else(|| {
                let names: Vec<&str> = study.cases.iter().map(|c| c.name.as_str()).collect();
                bad(format!("--case = {name}: allowed {}", names.join(", ")))
            })?],
        None => study.cases.clone(),
    };
    let single = conditions.len() == 1 && cases.len() == 1 && a.condition.is_some();
    let out = a.out.clone().unwrap_or_else(|| {
        let base = std::path::Path::new("results").join(&study.name);
        if single {
            base.join(&conditions[0].name)
        } else {
            base
        }
    });
    let mut stage = StagedOutput::new(&out)?;
    // (condition, case, at the given rise instead of the heat balance)
    let compare_given = !single
        && study.thermal.model == lubeopt::study::thermal::ThermalModel::HeatBalance
        && study.thermal.compare_with_given;
    let mut given_study = study.clone();
    given_study.thermal.model = lubeopt::study::thermal::ThermalModel::Given;
    let jobs: Vec<(usize, usize, bool)> = [false, true]
        .into_iter()
        .filter(|&g| !g || compare_given)
        .flat_map(|g| {
            let nj = cases.len();
            (0..conditions.len()).flat_map(move |i| (0..nj).map(move |j| (i, j, g)))
        })
        .collect();
    let bar = indicatif::ProgressBar::new(1000 * jobs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} {msg} {bar:40} {percent:>3}% elapsed {elapsed} left ≤ {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if a.format == Format::Json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let start = std::time::Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()?;
    let mut runs: Vec<ConditionRun> = Vec::new();
    let mut failures: Vec<String> = Vec::new();
    // Every condition × case at once (and their bearings inside): rayon keeps both cores busy
    // while one bearing's heat balance or cycle runs long.
    let done: Vec<std::sync::atomic::AtomicU64> = jobs
        .iter()
        .map(|_| std::sync::atomic::AtomicU64::new(0))
        .collect();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    bar.set_message(format!("0 of {} runs", jobs.len()));
    let results: Vec<_> = pool.install(|| {
        use rayon::prelude::*;
        jobs.par_iter()
            .enumerate()
            .map(|(k, &(i, j, given))| {
                let (c, case) = (&conditions[i], &cases[j]);
                let report = |f: f64| {
                    done[k].store((f * 1000.0) as u64, std::sync::atomic::Ordering::Relaxed);
                    let total: u64 = done
                        .iter()
                        .map(|d| d.load(std::sync::atomic::Ordering::Relaxed))
                        .sum();
                    bar.set_position(total);
                };
                let r = run_condition(
                    if given { &given_study } else { &study },
                    c,
                    case,
                    &DesignOverrides::default(),
                    settings,
                    &report,
                );
                let n = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                bar.set_message(format!("{n} of {} runs", jobs.len()));
                r
            })
            .collect()
    });
    let mut given_runs: Vec<ConditionRun> = Vec::new();
    for (run, &(i, j, given)) in results.into_iter().zip(&jobs) {
        let (c, case) = (&conditions[i], &cases[j]);
        match run {
            Ok(run) if given => given_runs.push(run),
            Ok(run) => runs.push(run),
            Err(e) if given => {
                bar.suspend(|| {
                    eprintln!("error: {e} (at the given rise; left out of the comparison)")
                });
                failures.push(format!("{} ({}, given rise): {e}", c.name, case.name));
            }
            // One condition's failure does not throw away the others of a study: it is
            // reported here, in report.md, and by the exit status.
            Err(e) if !single => {
                bar.suspend(|| eprintln!("error: {e} (the study goes on without it)"));
                failures.push(format!("{} ({}): {e}", c.name, case.name));
            }
            Err(e) => return Err(anyhow::anyhow!("{e}")),
        }
    }
    bar.finish_and_clear();
    if runs.is_empty() {
        anyhow::bail!("every condition failed: {}", failures.join("; "));
    }
    let wall_s = start.elapsed().as_secs_f64();
    if single {
        write_condition(&mut stage, &runs[0])?;
        let dir = stage.commit()?;
        let mut summary = condition_summary(&runs[0]);
        summary.wall_s = wall_s;
        match a.format {
            Format::Json => println!("{}", serde_json::to_string(&summary)?),
            Format::Table => {
                println!(
                    "{} / {} ({:.0} rpm, film {:.0} °C): results in {}",
                    summary.condition,
                    summary.case,
                    summary.speed_rpm,
                    summary.film_temperature_c,
                    dir.display()
                );
                println!("  bearing  min h_min µm  max p_max MPa  contact  hydraulic W  asperity W  periodic");
                for b in &summary.bearings {
                    println!(
                        "  MB{}     {:>10.3}  {:>13.1}  {:>7.4}  {:>11.1}  {:>10.3}  {}",
                        b.bearing,
                        b.min_h_min_um,
                        b.max_p_max_mpa,
                        b.contact_ratio,
                        b.hydraulic_power_w,
                        b.asperity_power_w,
                        b.periodic
                    );
                }
                println!(
                    "  total hydraulic {:.1} W, asperity {:.3} W; wall time {:.1} s",
                    summary.hydraulic_power_w, summary.asperity_power_w, wall_s
                );
            }
        }
        if !summary.periodic {
            eprintln!("warning: some bearings did not reach periodicity (see bearings.csv)");
        }
        return Ok(());
    }
    let names: Vec<String> = cases.iter().map(|c| c.name.clone()).collect();
    write_study_tables(&mut stage, &runs, &names)?;
    lubeopt::study::report::write_report(
        &mut stage,
        &study,
        &runs,
        &given_runs,
        settings,
        start.elapsed().as_secs_f64(),
        &failures,
    )?;
    let dir = stage.commit()?;
    #[derive(serde::Serialize)]
    struct StudyJson {
        study: String,
        wall_s: f64,
        endurance: Vec<(String, lubeopt::endurance::EnduranceFigures)>,
    }
    let endurance: Vec<_> = names
        .iter()
        .map(|n| (n.clone(), endurance_of(&runs, n)))
        .collect();
    match a.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string(&StudyJson {
                study: study.name.clone(),
                wall_s,
                endurance
            })?
        ),
        Format::Table => {
            println!(
                "{}: {} runs in {:.1} s, results in {}",
                study.name,
                runs.len(),
                wall_s,
                dir.display()
            );
            println!("  case        weighted hydraulic W  asperity W  min h_min µm  max p_max MPa");
            for (n, e) in &endurance {
                println!(
                    "  {:<10}  {:>20.1}  {:>10.3}  {:>12.3}  {:>13.1}",
                    n,
                    e.hydraulic_power_w,
                    e.asperity_power_w,
                    e.min_h_min_m * 1e6,
                    e.max_p_max_pa * 1e-6
                );
            }
        }
    }
    if !failures.is_empty() {
        anyhow::bail!(
            "{} of {} condition runs failed (results of the others are written, report.md lists the failures)",
            failures.len(),
            jobs.len()
        );
    }
    Ok(())
}

fn optimize_study(a: &OptimizeArgs) -> Result<()> {
    use lubeopt::study::design::load_optimization_study;
    use lubeopt::study::design::SecondObjective;
    use lubeopt::study::optimization::{optimize, write_outputs, OptimizeOptions, Stage};
    let mut study = load_optimization_study(a.study.as_deref()).map_err(|e| bad(e.to_string()))?;
    let mut spec = study.optimize.clone().ok_or_else(|| {
        bad(format!(
            "{}: no [optimize] section (design variables, limits)",
            study.origin.display()
        ))
    })?;
    // Overrides that change what the archive holds also change the default output folder,
    // so that a run with them never replaces the study's own results.
    let mut folder = study.name.clone();
    if let Some(suffix) = override_load_model(&mut study, a.load_model) {
        folder.push_str(suffix);
    }
    if let Some(o) = a.second_objective {
        let second = match o {
            SecondObjectiveArg::MinHMin => SecondObjective::MinHMin,
            SecondObjectiveArg::AsperityEnergy => SecondObjective::AsperityEnergy,
        };
        if second != spec.second_objective {
            folder.push_str(match second {
                SecondObjective::MinHMin => "-h-min",
                SecondObjective::AsperityEnergy => "-wear",
            });
            spec.second_objective = second;
        }
    }
    study.optimize = Some(spec.clone());
    let pool = thread_pool(a.threads)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| std::path::Path::new("results").join(&folder));
    let options = OptimizeOptions {
        max_evaluations: a.max_evaluations,
        seed: a.seed.unwrap_or(spec.seed),
        confirm: a.confirm.unwrap_or(spec.confirm),
    };
    let bar = evaluation_bar(0);
    let progress = |s: Stage| match s {
        Stage::Search {
            done,
            planned,
            feasible,
            best_w,
        } => {
            bar.set_length(planned as u64);
            bar.set_position(done as u64);
            bar.set_message(format!("feasible {feasible} best friction {best_w:.1} W"));
        }
        Stage::Refine { iterations } => {
            bar.set_message(format!(
                "refining the best design (≤ {iterations} Nelder–Mead iterations)"
            ));
        }
        Stage::Sensitivity { planned } => {
            bar.set_message(format!("sensitivities ({planned} designs)"));
        }
        Stage::Confirm { planned } => {
            bar.set_message(format!("confirming {planned} designs at full numerics"));
        }
        Stage::Check { fidelity } => {
            bar.set_message(format!("checking the recommendation on {fidelity}"));
        }
    };
    let (outcome, warnings) = pool
        .install(|| optimize(&study, &spec, &out, &options, &progress))
        .map_err(|e| match e {
            lubeopt::study::optimization::OptimizationError::Optimize(
                lubeopt::optimize::OptimizeError::BadSettings { .. },
            ) => bad(format!("optimizer: {e}")),
            // The output folder's archive is of another layout: a user input, nothing written.
            lubeopt::study::optimization::OptimizationError::Optimize(
                lubeopt::optimize::OptimizeError::HeaderMismatch { .. },
            ) => bad(e.to_string()),
            other => anyhow::anyhow!(other),
        })?;
    bar.finish_and_clear();
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let dir = write_outputs(&study, &spec, &outcome, &out)?;
    println!(
        "{}: {} designs on the front ({} explored, {} new simulations, {:.0} s), results in {}",
        study.name,
        outcome.front.len(),
        outcome.explored.len(),
        outcome.simulations,
        outcome.wall_s,
        dir.display()
    );
    for d in outcome.front.iter().take(5) {
        println!(
            "  {:?}  friction {:>8.1} W  worst h_min {:>6.3} µm  wear proxy {:.4} kJ/h",
            d.x,
            d.figures.friction_power_w,
            d.figures.min_h_min_um,
            d.figures.asperity_energy_kj_per_h
        );
    }
    Ok(())
}

/// A thread pool of `threads` workers (all cores when `None`); exit code 2 outside 1 to 256.
fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if let Some(t) = threads {
        if !(1..=256).contains(&t) {
            return Err(bad(format!("--threads = {t}: allowed 1 to 256")));
        }
    }
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()?)
}

/// The progress bar of design evaluations (the message carries the feasible count).
fn evaluation_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} evaluations {pos}/{len} {bar:30} {msg} elapsed {elapsed} left ≈ {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn sweep_error(e: lubeopt::study::sweep::SweepError) -> anyhow::Error {
    if e.is_input() {
        bad(e.to_string())
    } else {
        anyhow::anyhow!(e)
    }
}

fn sweep_study(a: &SweepArgs) -> Result<()> {
    use lubeopt::study::design::load_optimization_study;
    use lubeopt::study::sweep;
    let mut study = load_optimization_study(a.study.as_deref()).map_err(|e| bad(e.to_string()))?;
    let suffix = override_load_model(&mut study, a.load_model);
    let plan = sweep::plan(&study, a.seed).map_err(|e| bad(e.to_string()))?;
    let pool = thread_pool(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| match suffix {
        Some(suffix) => std::path::Path::new("results")
            .join(format!("{}{suffix}", study.name))
            .join("sweep"),
        None => sweep::default_dir(&study),
    });
    if a.shard.is_none() && !out.join(sweep::ARCHIVE).exists() {
        let shards = std::fs::read_dir(&out).into_iter().flatten().flatten();
        if shards
            .into_iter()
            .any(|e| sweep::Shard::of_archive_name(&e.file_name().to_string_lossy()).is_some())
        {
            eprintln!(
                "warning: {} holds shard archives but no evaluations.csv: run `lubeopt merge {}` first to reuse them",
                out.display(),
                out.display()
            );
        }
    }
    let bar = evaluation_bar(0);
    let resumed = std::sync::Once::new();
    let start = Instant::now();
    let run = pool
        .install(|| {
            sweep::run(&study, &plan, &out, a.shard, a.max_evaluations, &|p| {
                bar.set_length(p.total as u64);
                bar.set_position(p.done as u64);
                // Designs answered by the archive at the start must not speed up the estimate.
                resumed.call_once(|| bar.reset_eta());
                bar.set_message(format!("feasible {}", p.feasible));
            })
        })
        .map_err(sweep_error)?;
    bar.finish_and_clear();
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let feasible = run.rows.iter().filter(|r| r.feasible(&plan.space)).count();
    let failed = run
        .rows
        .iter()
        .filter(|r| matches!(r.outcome, sweep::Outcome::Failed(_)))
        .count();
    let part = a
        .shard
        .map_or_else(String::new, |s| format!(", shard {s}: {}", run.rows.len()));
    println!(
        "{}: {} designs{part}; {} simulated now, {} from the archive, {} left; {} feasible, {} failed; {:.1} s; archive {}",
        study.name,
        plan.designs.len(),
        run.simulated,
        run.from_archive,
        run.pending,
        feasible,
        failed,
        start.elapsed().as_secs_f64(),
        run.archive.display()
    );
    if a.shard.is_some() {
        println!(
            "merge the shards with `lubeopt merge {}`, then `lubeopt sweep STUDY --out {}` writes sweep.csv and sweep_maps.svg",
            out.display(),
            out.display()
        );
        return Ok(());
    }
    let mut stage = lubeopt::output::StagedOutput::new(&out)?;
    sweep::write_results(&mut stage, &study, &plan, &run.rows)?;
    let dir = stage.commit()?;
    println!(
        "results in {} (sweep.csv, sweep_maps.svg){}",
        dir.display(),
        if run.pending > 0 {
            "; rerun to evaluate the designs left"
        } else {
            ""
        }
    );
    Ok(())
}

fn merge_archives(a: &MergeArgs) -> Result<()> {
    let m = lubeopt::study::sweep::merge_shards(&a.dir).map_err(sweep_error)?;
    for w in &m.report.warnings {
        eprintln!("warning: {w}");
    }
    for s in &m.missing {
        eprintln!(
            "warning: shard {s} ({}) is missing from {}",
            s.archive_name(),
            a.dir.display()
        );
    }
    if m.report.conflicts > 0 {
        eprintln!(
            "warning: {} rows repeat a design with different figures; the first was kept",
            m.report.conflicts
        );
    }
    println!(
        "merged {} archives into {}: {} designs, {} duplicates, {} conflicting (same design, other figures)",
        m.inputs.len(),
        m.output.display(),
        m.report.rows,
        m.report.duplicates,
        m.report.conflicts
    );
    Ok(())
}
