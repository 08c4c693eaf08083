//! The evaluation archive: one CSV row per evaluated design, appended and flushed as soon as the
//! evaluation finishes, so a killed run loses nothing it had finished and a re-run resumes.
//!
//! # File format
//! Header `id, <variables…>, <objectives…>, <margins…>, status, reason, wall_s, fidelity`, with
//! the variable, objective and margin column names given by the caller ([`ArchiveLayout`]).
//! Numbers are written with Rust's shortest round-trip formatting (`{:?}`), so reading a value
//! back gives the same bits; `status` is `ok` or `failed`, `reason` the failure text (line
//! breaks replaced by spaces so that every row is one line), `wall_s` the evaluation's wall time.
//!
//! # Design identity
//! `id` is [`design_id`]: the FNV-1a 64-bit hash, in hex, of the design rounded to 12
//! significant digits ([`canonical_design`]) and of the fidelity label. [`Archived`] evaluates
//! the inner problem *at the canonical design*, so a row is a complete record (evaluating its
//! `x` reproduces it) and the evaluation is a function of the id alone, whichever run, shard or
//! thread produced it.
//!
//! # Robustness
//! A last line without its line break (a run killed mid-write) is dropped with an
//! [`ArchiveWarning`] and cut from the file before appending; a header that differs from the
//! expected one is an [`OptimizeError::HeaderMismatch`] naming the file; any other unreadable
//! line is an error with its line number. Rows are flushed to the operating system after each
//! append (safe against a killed process, not against a power cut: no fsync per row).

use std::collections::HashMap;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

use super::{evaluate_checked, Bounds, Evaluation, OptimizeError, Problem, Result, Status};

/// Columns of the archive that follow the header's fixed `id` column.
const TRAILER: [&str; 4] = ["status", "reason", "wall_s", "fidelity"];

/// Names of the variable, objective and margin columns of an archive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArchiveLayout {
    /// One name per design variable (e.g. `clearance_um`).
    pub variables: Vec<String>,
    /// One name per objective.
    pub objectives: Vec<String>,
    /// One name per constraint margin.
    pub margins: Vec<String>,
}

impl ArchiveLayout {
    /// Layout from column names.
    pub fn new<S: Into<String>>(
        variables: impl IntoIterator<Item = S>,
        objectives: impl IntoIterator<Item = S>,
        margins: impl IntoIterator<Item = S>,
    ) -> Self {
        Self {
            variables: variables.into_iter().map(Into::into).collect(),
            objectives: objectives.into_iter().map(Into::into).collect(),
            margins: margins.into_iter().map(Into::into).collect(),
        }
    }

    /// Layout with generic names `x0…`, `f0…`, `g0…` for a problem's dimensions.
    pub fn generic(n_variables: usize, n_objectives: usize, n_constraints: usize) -> Self {
        Self {
            variables: (0..n_variables).map(|i| format!("x{i}")).collect(),
            objectives: (0..n_objectives).map(|i| format!("f{i}")).collect(),
            margins: (0..n_constraints).map(|i| format!("g{i}")).collect(),
        }
    }

    /// The full CSV header.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["id".to_string()];
        h.extend(self.variables.iter().cloned());
        h.extend(self.objectives.iter().cloned());
        h.extend(self.margins.iter().cloned());
        h.extend(TRAILER.iter().map(|s| s.to_string()));
        h
    }

    fn validate(&self) -> Result<()> {
        let header = self.header();
        for (i, name) in header.iter().enumerate() {
            let bad = if name.is_empty() || name.contains(['\n', '\r', '"', ',']) {
                Some("must be non-empty, without commas, quotes or line breaks")
            } else if header[..i].contains(name) {
                Some("is used twice (or is a reserved column)")
            } else {
                None
            };
            if let Some(why) = bad {
                return Err(OptimizeError::BadSettings {
                    field: "archive layout",
                    reason: format!("column name {name:?} {why}"),
                });
            }
        }
        Ok(())
    }
}

/// One archived evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// [`design_id`] of `x` and `fidelity`.
    pub id: String,
    /// The canonical design ([`canonical_design`]).
    pub x: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
    /// Fidelity label (e.g. `coarse`, `fine`).
    pub fidelity: String,
}

impl Record {
    /// A record of `evaluation` at the canonical form of `x`, with a normalised evaluation
    /// (canonical NaN, one-line reason) so that it equals what the file gives back.
    pub fn new(x: &[f64], evaluation: Evaluation, fidelity: &str) -> Self {
        let x = canonical_design(x);
        Self {
            id: design_id(&x, fidelity),
            x,
            evaluation: normalise(evaluation),
            fidelity: fidelity.to_string(),
        }
    }
}

/// Something tolerated while reading an archive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ArchiveWarning {
    /// The last line had no line break (the writer was killed mid-row); it was ignored.
    TruncatedLastLine {
        /// File involved.
        path: PathBuf,
        /// 1-based line number of the partial line.
        line: u64,
        /// Bytes dropped.
        bytes: usize,
    },
    /// A row repeated an id already read; the first row was kept.
    DuplicateId {
        /// File involved.
        path: PathBuf,
        /// 1-based line number of the repeated row.
        line: u64,
        /// The id.
        id: String,
    },
}

impl fmt::Display for ArchiveWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TruncatedLastLine { path, line, bytes } => write!(
                f,
                "{}: ignored truncated last line {line} ({bytes} bytes, a run killed mid-write)",
                path.display()
            ),
            Self::DuplicateId { path, line, id } => write!(
                f,
                "{}: line {line} repeats id {id}; the first row is kept",
                path.display()
            ),
        }
    }
}

/// Design rounded to 12 significant digits (negative zero made positive): the form that is
/// hashed, archived and evaluated by [`Archived`].
pub fn canonical_design(x: &[f64]) -> Vec<f64> {
    x.iter()
        .map(|&v| {
            if !v.is_finite() {
                return v;
            }
            // Rust's float formatting rounds correctly, so this is exact decimal rounding.
            let r: f64 = format!("{v:.11e}").parse().expect("formatted float parses");
            if r == 0.0 {
                0.0
            } else {
                r
            }
        })
        .collect()
}

/// Stable key of a design and fidelity: 16 hex digits of FNV-1a-64 over the little-endian bit
/// patterns of [`canonical_design`]`(x)`, a 0xff separator and the fidelity label's bytes.
pub fn design_id(x: &[f64], fidelity: &str) -> String {
    let mut bytes: Vec<u8> = canonical_design(x)
        .into_iter()
        .flat_map(|v| v.to_bits().to_le_bytes())
        .collect();
    bytes.push(0xff);
    bytes.extend_from_slice(fidelity.as_bytes());
    format!("{:016x}", fnv1a64(&bytes))
}

/// FNV-1a 64-bit hash of a byte string (stable across platforms and releases).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

fn normalise(mut e: Evaluation) -> Evaluation {
    let canon = |v: &mut f64| {
        if v.is_nan() {
            *v = f64::NAN;
        }
    };
    e.objectives.iter_mut().for_each(canon);
    e.margins.iter_mut().for_each(canon);
    canon(&mut e.wall_s);
    if let Status::Failed(r) = &mut e.status {
        *r = r.replace(['\n', '\r'], " ");
    }
    e
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OptimizeError + '_ {
    move |source| OptimizeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn csv_err(path: &Path) -> impl FnOnce(csv::Error) -> OptimizeError + '_ {
    move |source| OptimizeError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

/// A file's complete lines: the header (if any), the data rows with their 1-based line
/// numbers, and the length of the complete part. A trailing partial line is reported, not
/// returned.
struct RawFile {
    header: Option<Vec<String>>,
    rows: Vec<(u64, csv::StringRecord)>,
    complete_len: usize,
    warning: Option<ArchiveWarning>,
}

fn read_raw(path: &Path) -> Result<RawFile> {
    let bytes = fs::read(path).map_err(io_err(path))?;
    let complete_len = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let lines_complete = bytes[..complete_len]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64;
    let warning = (complete_len < bytes.len()).then(|| ArchiveWarning::TruncatedLastLine {
        path: path.to_path_buf(),
        line: lines_complete + 1,
        bytes: bytes.len() - complete_len,
    });
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(&bytes[..complete_len]);
    let mut header = None;
    let mut rows = Vec::new();
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(csv_err(path))?;
        let line = rec.position().map_or(i as u64 + 1, |p| p.line());
        if header.is_none() {
            header = Some(rec.iter().map(str::to_string).collect());
        } else {
            rows.push((line, rec));
        }
    }
    Ok(RawFile {
        header,
        rows,
        complete_len,
        warning,
    })
}

fn format_f64(v: f64) -> String {
    format!("{v:?}")
}

fn record_fields(r: &Record) -> Vec<String> {
    let e = &r.evaluation;
    let mut f = vec![r.id.clone()];
    f.extend(r.x.iter().map(|&v| format_f64(v)));
    f.extend(e.objectives.iter().map(|&v| format_f64(v)));
    f.extend(e.margins.iter().map(|&v| format_f64(v)));
    let (status, reason) = match &e.status {
        Status::Ok => ("ok", String::new()),
        Status::Failed(r) => ("failed", r.replace(['\n', '\r'], " ")),
    };
    f.push(status.to_string());
    f.push(reason);
    f.push(format_f64(e.wall_s));
    f.push(r.fidelity.clone());
    f
}

fn parse_record(
    layout: &ArchiveLayout,
    rec: &csv::StringRecord,
    path: &Path,
    line: u64,
) -> Result<Record> {
    let err = |reason: String| OptimizeError::Parse {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let expected = layout.header().len();
    if rec.len() != expected {
        return Err(err(format!(
            "{} fields, the header has {expected}",
            rec.len()
        )));
    }
    let num = |i: usize| -> Result<f64> {
        rec[i]
            .parse::<f64>()
            .map_err(|_| err(format!("column {} is not a number: {:?}", i + 1, &rec[i])))
    };
    let (nv, no, nm) = (
        layout.variables.len(),
        layout.objectives.len(),
        layout.margins.len(),
    );
    let x = (1..1 + nv).map(num).collect::<Result<Vec<_>>>()?;
    let objectives = (1 + nv..1 + nv + no).map(num).collect::<Result<Vec<_>>>()?;
    let margins = (1 + nv + no..1 + nv + no + nm)
        .map(num)
        .collect::<Result<Vec<_>>>()?;
    let t = 1 + nv + no + nm;
    let status = match &rec[t] {
        "ok" => Status::Ok,
        "failed" => Status::Failed(rec[t + 1].to_string()),
        other => return Err(err(format!("status {other:?} is neither ok nor failed"))),
    };
    let wall_s = num(t + 2)?;
    let fidelity = rec[t + 3].to_string();
    let id = design_id(&x, &fidelity);
    if id != rec[0] {
        return Err(err(format!(
            "id {} does not match its design and fidelity (expected {id})",
            &rec[0]
        )));
    }
    Ok(Record {
        id,
        x,
        evaluation: Evaluation {
            objectives,
            margins,
            status,
            wall_s,
        },
        fidelity,
    })
}

/// An open archive file: the records read from it and an appending writer.
pub struct Archive {
    path: PathBuf,
    layout: ArchiveLayout,
    records: Vec<Record>,
    index: HashMap<String, usize>,
    writer: csv::Writer<File>,
}

impl fmt::Debug for Archive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Archive")
            .field("path", &self.path)
            .field("layout", &self.layout)
            .field("records", &self.records.len())
            .finish()
    }
}

impl Archive {
    /// Opens the archive at `path`, creating it (with its header) if it does not exist or is
    /// empty, otherwise loading its rows. A truncated last line is cut from the file and
    /// reported in the warnings; a header other than `layout`'s is an error.
    pub fn open(
        path: impl AsRef<Path>,
        layout: ArchiveLayout,
    ) -> Result<(Self, Vec<ArchiveWarning>)> {
        let path = path.as_ref();
        layout.validate()?;
        let header = layout.header();
        let mut warnings = Vec::new();
        let mut records = Vec::new();
        let mut index = HashMap::new();
        let exists = path.exists() && fs::metadata(path).map_err(io_err(path))?.len() > 0;
        let mut fresh = !exists;
        if exists {
            let raw = read_raw(path)?;
            match &raw.header {
                Some(found) if *found != header => {
                    return Err(OptimizeError::HeaderMismatch {
                        path: path.to_path_buf(),
                        expected: header,
                        found: found.clone(),
                    })
                }
                Some(_) => {}
                None => {
                    // Not even the header line is complete: accept a cut-off expected header.
                    let text = fs::read_to_string(path).map_err(io_err(path))?;
                    if !header.join(",").starts_with(text.as_str()) {
                        return Err(OptimizeError::HeaderMismatch {
                            path: path.to_path_buf(),
                            expected: header,
                            found: text.split(',').map(str::to_string).collect(),
                        });
                    }
                    fresh = true;
                }
            }
            if let Some(w) = raw.warning {
                warnings.push(w);
            }
            for (line, rec) in &raw.rows {
                let r = parse_record(&layout, rec, path, *line)?;
                if index.contains_key(&r.id) {
                    warnings.push(ArchiveWarning::DuplicateId {
                        path: path.to_path_buf(),
                        line: *line,
                        id: r.id,
                    });
                    continue;
                }
                index.insert(r.id.clone(), records.len());
                records.push(r);
            }
            if !fresh && raw.complete_len < fs::metadata(path).map_err(io_err(path))?.len() as usize
            {
                // Cut the partial line so the next row starts on a line of its own.
                let f = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(io_err(path))?;
                f.set_len(raw.complete_len as u64).map_err(io_err(path))?;
            }
        }
        let file = if fresh {
            File::create(path).map_err(io_err(path))?
        } else {
            OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(io_err(path))?
        };
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        if fresh {
            writer.write_record(&header).map_err(csv_err(path))?;
            writer.flush().map_err(io_err(path))?;
        }
        Ok((
            Self {
                path: path.to_path_buf(),
                layout,
                records,
                index,
                writer,
            },
            warnings,
        ))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Column names.
    pub fn layout(&self) -> &ArchiveLayout {
        &self.layout
    }

    /// Records in file order.
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether there are no records.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The record with this id.
    pub fn get(&self, id: &str) -> Option<&Record> {
        self.index.get(id).map(|&i| &self.records[i])
    }

    /// Appends a record and flushes it to the file; returns `false` (and writes nothing) if its
    /// id is already archived. Errors if its shape does not match the layout.
    pub fn append(&mut self, record: Record) -> Result<bool> {
        let l = &self.layout;
        let e = &record.evaluation;
        if record.x.len() != l.variables.len()
            || e.objectives.len() != l.objectives.len()
            || e.margins.len() != l.margins.len()
        {
            return Err(OptimizeError::BadProblem(format!(
                "record with {} variables, {} objectives, {} margins does not fit archive {}",
                record.x.len(),
                e.objectives.len(),
                e.margins.len(),
                self.path.display()
            )));
        }
        if self.index.contains_key(&record.id) {
            return Ok(false);
        }
        let path = self.path.clone();
        self.writer
            .write_record(record_fields(&record))
            .map_err(csv_err(&path))?;
        self.writer.flush().map_err(io_err(&path))?;
        self.index.insert(record.id.clone(), self.records.len());
        self.records.push(record);
        Ok(true)
    }
}

/// A [`Problem`] that answers from an [`Archive`] when it can and otherwise evaluates the
/// inner problem at the canonical design, timing it, and appends the result at once.
///
/// Re-running a seeded optimizer on a partly filled archive therefore reproduces the
/// uninterrupted run exactly while calling the inner problem only for designs not archived.
/// Thread safe: lookups and appends hold a mutex, evaluations run outside it. Two threads
/// asking for the same new design at the same moment may both evaluate it; one row is kept.
/// The recorded `wall_s` is the measured time of the inner call.
pub struct Archived<P> {
    problem: P,
    fidelity: String,
    archive: Mutex<Archive>,
    calls: AtomicUsize,
    hits: AtomicUsize,
    write_error: Mutex<Option<String>>,
}

impl<P: Problem> Archived<P> {
    /// Wraps `problem` with `archive` for evaluations at `fidelity`. Errors if the archive's
    /// layout does not have the problem's dimensions.
    pub fn new(problem: P, archive: Archive, fidelity: impl Into<String>) -> Result<Self> {
        let l = archive.layout();
        if l.variables.len() != problem.n_variables()
            || l.objectives.len() != problem.n_objectives()
            || l.margins.len() != problem.n_constraints()
        {
            return Err(OptimizeError::BadProblem(format!(
                "archive {} has {} variables, {} objectives, {} margins; the problem {}, {}, {}",
                archive.path().display(),
                l.variables.len(),
                l.objectives.len(),
                l.margins.len(),
                problem.n_variables(),
                problem.n_objectives(),
                problem.n_constraints()
            )));
        }
        Ok(Self {
            problem,
            fidelity: fidelity.into(),
            archive: Mutex::new(archive),
            calls: AtomicUsize::new(0),
            hits: AtomicUsize::new(0),
            write_error: Mutex::new(None),
        })
    }

    /// Calls made to the inner problem.
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::SeqCst)
    }

    /// Evaluations answered from the archive.
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::SeqCst)
    }

    /// The fidelity label.
    pub fn fidelity(&self) -> &str {
        &self.fidelity
    }

    /// Locked access to the archive.
    pub fn archive(&self) -> MutexGuard<'_, Archive> {
        lock(&self.archive)
    }

    /// The first error met while appending, if any (the evaluation itself was still returned).
    pub fn write_error(&self) -> Option<String> {
        lock(&self.write_error).clone()
    }

    /// The wrapped problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// The inner problem and the archive; errors if an append failed during the run.
    pub fn into_parts(self) -> Result<(P, Archive)> {
        let archive = self.archive.into_inner().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = self
            .write_error
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
        {
            return Err(OptimizeError::Io {
                path: archive.path().to_path_buf(),
                source: std::io::Error::other(e),
            });
        }
        Ok((self.problem, archive))
    }
}

/// A panic in another thread's evaluation must not lose the archive: ignore poisoning (the
/// archive is only mutated by `append`, which leaves it consistent).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl<P: Problem> Problem for Archived<P> {
    fn bounds(&self) -> &[Bounds] {
        self.problem.bounds()
    }
    fn n_objectives(&self) -> usize {
        self.problem.n_objectives()
    }
    fn n_constraints(&self) -> usize {
        self.problem.n_constraints()
    }
    fn snap(&self, x: &mut [f64]) {
        self.problem.snap(x)
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let xc = canonical_design(x);
        let id = design_id(&xc, &self.fidelity);
        if let Some(r) = lock(&self.archive).get(&id) {
            self.hits.fetch_add(1, Ordering::SeqCst);
            return r.evaluation.clone();
        }
        let start = Instant::now();
        let mut e = evaluate_checked(&self.problem, &xc);
        e.wall_s = start.elapsed().as_secs_f64();
        self.calls.fetch_add(1, Ordering::SeqCst);
        let record = Record::new(&xc, e, &self.fidelity);
        let mut archive = lock(&self.archive);
        if let Err(err) = archive.append(record.clone()) {
            lock(&self.write_error).get_or_insert(err.to_string());
            return record.evaluation;
        }
        // If another thread archived the same design meanwhile, answer with its row.
        archive
            .get(&id)
            .map_or(record.evaluation, |r| r.evaluation.clone())
    }
}

/// Indices of the designs in shard `k` of `n` (1-based `k`): design `i` belongs to the shard
/// with `i % n == k − 1`.
pub fn shard_indices(len: usize, k: usize, n: usize) -> Result<Vec<usize>> {
    if n == 0 || k == 0 || k > n {
        return Err(OptimizeError::BadSettings {
            field: "shard",
            reason: format!("shard {k} of {n}: need 1 <= k <= n"),
        });
    }
    Ok((k - 1..len).step_by(n).collect())
}

/// The designs of shard `k` of `n` (see [`shard_indices`]), in their original order.
pub fn shard<T: Clone>(designs: &[T], k: usize, n: usize) -> Result<Vec<T>> {
    Ok(shard_indices(designs.len(), k, n)?
        .into_iter()
        .map(|i| designs[i].clone())
        .collect())
}

/// What [`merge`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeReport {
    /// Rows written.
    pub rows: usize,
    /// Rows dropped because their id was already merged.
    pub duplicates: usize,
    /// Of those, rows whose content (other than `wall_s`) differed from the kept one.
    pub conflicts: usize,
    /// Tolerated problems in the inputs (truncated last lines).
    pub warnings: Vec<ArchiveWarning>,
}

/// Joins archives with identical headers into `output`, keeping the first row of each id (in
/// input order). Writes a temporary file beside `output` and renames it into place, so
/// `output` is never half-written and may be one of the inputs. Errors, naming the file, on a
/// header that differs from the first input's.
pub fn merge<Q: AsRef<Path>>(inputs: &[Q], output: impl AsRef<Path>) -> Result<MergeReport> {
    let output = output.as_ref();
    if inputs.is_empty() {
        return Err(OptimizeError::BadSettings {
            field: "inputs",
            reason: "nothing to merge".into(),
        });
    }
    let mut header: Option<Vec<String>> = None;
    let mut kept: Vec<csv::StringRecord> = Vec::new();
    let mut by_id: HashMap<String, usize> = HashMap::new();
    let mut report = MergeReport {
        rows: 0,
        duplicates: 0,
        conflicts: 0,
        warnings: Vec::new(),
    };
    for input in inputs {
        let path = input.as_ref();
        let raw = read_raw(path)?;
        report.warnings.extend(raw.warning);
        let Some(h) = raw.header else {
            return Err(OptimizeError::Parse {
                path: path.to_path_buf(),
                line: 1,
                reason: "no header line".into(),
            });
        };
        if h.first().map(String::as_str) != Some("id")
            || h.len() < 1 + TRAILER.len()
            || h[h.len() - TRAILER.len()..] != TRAILER
        {
            return Err(OptimizeError::Parse {
                path: path.to_path_buf(),
                line: 1,
                reason: format!("not an evaluation archive header: {}", h.join(",")),
            });
        }
        match &header {
            None => header = Some(h),
            Some(first) if *first != h => {
                return Err(OptimizeError::HeaderMismatch {
                    path: path.to_path_buf(),
                    expected: first.clone(),
                    found: h,
                })
            }
            Some(_) => {}
        }
        let width = header.as_ref().map_or(0, Vec::len);
        let wall = width - 2; // index of wall_s
        for (line, rec) in raw.rows {
            if rec.len() != width {
                return Err(OptimizeError::Parse {
                    path: path.to_path_buf(),
                    line,
                    reason: format!("{} fields, the header has {width}", rec.len()),
                });
            }
            let id = rec[0].to_string();
            if let Some(&i) = by_id.get(&id) {
                report.duplicates += 1;
                let differs = (0..width).any(|c| c != wall && kept[i][c] != rec[c]);
                report.conflicts += usize::from(differs);
                continue;
            }
            by_id.insert(id, kept.len());
            kept.push(rec);
        }
    }
    let header = header.expect("at least one input");
    let name = output
        .file_name()
        .map_or_else(|| "archive".into(), |n| n.to_string_lossy().into_owned());
    let tmp = output.with_file_name(format!(".{name}.merge-{}.tmp", std::process::id()));
    let write = || -> Result<()> {
        let file = File::create(&tmp).map_err(io_err(&tmp))?;
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        w.write_record(&header).map_err(csv_err(&tmp))?;
        for rec in &kept {
            w.write_record(rec).map_err(csv_err(&tmp))?;
        }
        let mut file = w.into_inner().map_err(|e| OptimizeError::Io {
            path: tmp.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        file.flush().map_err(io_err(&tmp))?;
        file.sync_all().map_err(io_err(&tmp))?;
        fs::rename(&tmp, output).map_err(io_err(output))
    };
    if let Err(e) = write() {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    report.rows = kept.len();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lubeopt-archive-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn canonical_rounding_and_id() {
        let x = [0.1 + 0.2, -0.0, 1.0 / 3.0];
        let c = canonical_design(&x);
        assert_eq!(c, vec![0.3, 0.0, 0.333333333333]);
        assert!(c[1].is_sign_positive());
        assert_eq!(design_id(&x, "fine"), design_id(&c, "fine"));
        assert_ne!(design_id(&x, "fine"), design_id(&x, "coarse"));
        assert_ne!(design_id(&[1.0, 2.0], ""), design_id(&[2.0, 1.0], ""));
        assert_eq!(design_id(&x, "fine").len(), 16);
        // FNV-1a reference: the empty input hashes to the offset basis.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        h ^= 0xff;
        h = h.wrapping_mul(0x100_0000_01b3);
        assert_eq!(design_id(&[], ""), format!("{h:016x}"));
    }

    #[test]
    fn layout_names_are_checked() {
        let d = tmpdir("layout");
        let bad = ArchiveLayout::new(["a", "a"], ["f"], Vec::<&str>::new());
        assert!(Archive::open(d.join("a.csv"), bad).is_err());
        let reserved = ArchiveLayout::new(["status"], ["f"], Vec::<&str>::new());
        assert!(Archive::open(d.join("b.csv"), reserved).is_err());
        let comma = ArchiveLayout::new(["a,b"], ["f"], Vec::<&str>::new());
        assert!(Archive::open(d.join("c.csv"), comma).is_err());
    }

    #[test]
    fn special_values_and_failures_round_trip() {
        let d = tmpdir("special");
        let path = d.join("a.csv");
        let layout = ArchiveLayout::new(["clearance_um"], ["f"], ["g"]);
        let recs = vec![
            Record::new(
                &[1e-300],
                Evaluation::ok(vec![f64::INFINITY], vec![-0.0]),
                "x",
            ),
            Record::new(
                &[5e300],
                Evaluation::failed("line one\nline two, with \"quotes\"", 1, 1),
                "x",
            ),
        ];
        {
            let (mut a, w) = Archive::open(&path, layout.clone()).unwrap();
            assert!(w.is_empty());
            for r in &recs {
                assert!(a.append(r.clone()).unwrap());
                assert!(!a.append(r.clone()).unwrap());
            }
        }
        let (a, w) = Archive::open(&path, layout).unwrap();
        assert!(w.is_empty());
        assert_eq!(a.len(), 2);
        for (r, back) in recs.iter().zip(a.records()) {
            assert_eq!(r.id, back.id);
            assert_eq!(r.x[0].to_bits(), back.x[0].to_bits());
            assert_eq!(r.evaluation.status, back.evaluation.status);
            for (u, v) in r
                .evaluation
                .objectives
                .iter()
                .zip(&back.evaluation.objectives)
            {
                assert_eq!(u.to_bits(), v.to_bits());
            }
            for (u, v) in r.evaluation.margins.iter().zip(&back.evaluation.margins) {
                assert_eq!(u.to_bits(), v.to_bits());
            }
        }
        assert_eq!(
            a.records()[1].evaluation.status,
            Status::Failed("line one line two, with \"quotes\"".into())
        );
    }

    #[test]
    fn header_mismatch_and_bad_rows_name_the_file() {
        let d = tmpdir("mismatch");
        let path = d.join("a.csv");
        fs::write(&path, "id,x0,f0,status,reason,wall_s,fidelity\n").unwrap();
        let err = Archive::open(&path, ArchiveLayout::generic(2, 1, 0)).unwrap_err();
        assert!(matches!(err, OptimizeError::HeaderMismatch { .. }));
        assert!(err.to_string().contains("a.csv"), "{err}");

        let layout = ArchiveLayout::generic(1, 1, 0);
        fs::write(
            &path,
            "id,x0,f0,status,reason,wall_s,fidelity\nzz,1.0,2.0,ok,,0.0,\n",
        )
        .unwrap();
        let err = Archive::open(&path, layout.clone()).unwrap_err();
        assert!(matches!(err, OptimizeError::Parse { line: 2, .. }), "{err}");

        // A cut-off header (killed before the first row) is accepted and rewritten.
        fs::write(&path, "id,x0,f").unwrap();
        let (a, w) = Archive::open(&path, layout.clone()).unwrap();
        assert!(a.is_empty());
        assert_eq!(w.len(), 1);
        drop(a);
        assert_eq!(
            fs::read_to_string(&path).unwrap(),
            "id,x0,f0,status,reason,wall_s,fidelity\n"
        );
    }

    #[test]
    fn shards_partition_in_order() {
        let v: Vec<usize> = (0..10).collect();
        assert_eq!(shard(&v, 1, 3).unwrap(), vec![0, 3, 6, 9]);
        assert_eq!(shard(&v, 3, 3).unwrap(), vec![2, 5, 8]);
        assert!(shard(&v, 0, 3).is_err());
        assert!(shard(&v, 4, 3).is_err());
        let mut all: Vec<usize> = (1..=4).flat_map(|k| shard(&v, k, 4).unwrap()).collect();
        all.sort_unstable();
        assert_eq!(all, v);
    }
}
