//! Result files: staged writes (nothing a user had is half-overwritten), CSV records and SVG
//! plots. Owns file formats and the plotting style; knows nothing of the physics.

mod plot;

pub(crate) use plot::{err as plot_error, register_font};
pub use plot::{line_plot, orbit_plot, scatter_plot, Series};

use std::fs;
use std::path::{Path, PathBuf};

/// Errors writing results.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Filesystem error.
    #[error("{path}: {message}")]
    Io {
        /// Path involved.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// Plot file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn io(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// A set of result files written to a staging folder beside the destination and moved into
/// place only by [`StagedOutput::commit`]: an interrupted or failed run leaves the previous
/// results untouched.
#[derive(Debug)]
pub struct StagedOutput {
    dest: PathBuf,
    stage: PathBuf,
    files: Vec<String>,
}

impl StagedOutput {
    /// Starts staging results for folder `dest`.
    pub fn new(dest: &Path) -> Result<Self, OutputError> {
        let parent = dest
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_else(|| "out".into());
        let stage = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if stage.exists() {
            fs::remove_dir_all(&stage).map_err(|e| io(&stage, e))?;
        }
        fs::create_dir_all(&stage).map_err(|e| io(&stage, e))?;
        Ok(Self {
            dest: dest.to_path_buf(),
            stage,
            files: Vec::new(),
        })
    }

    /// Path of a staged file (to hand to writers such as the plotters).
    pub fn path(&mut self, file: &str) -> PathBuf {
        if !self.files.iter().any(|f| f == file) {
            self.files.push(file.to_string());
        }
        self.stage.join(file)
    }

    /// Writes a staged text file.
    pub fn write(&mut self, file: &str, text: &str) -> Result<(), OutputError> {
        let p = self.path(file);
        fs::write(&p, text).map_err(|e| io(&p, e))
    }

    /// Writes serializable rows as a staged CSV file (header from the field names).
    pub fn write_csv<R: serde::Serialize>(
        &mut self,
        file: &str,
        rows: &[R],
    ) -> Result<(), OutputError> {
        let p = self.path(file);
        let mut w = csv::Writer::from_path(&p).map_err(|e| io(&p, e))?;
        for r in rows {
            w.serialize(r).map_err(|e| io(&p, e))?;
        }
        w.flush().map_err(|e| io(&p, e))
    }

    /// Moves every staged file into the destination folder (each by an atomic rename).
    pub fn commit(self) -> Result<PathBuf, OutputError> {
        fs::create_dir_all(&self.dest).map_err(|e| io(&self.dest, e))?;
        for f in &self.files {
            let from = self.stage.join(f);
            let to = self.dest.join(f);
            fs::rename(&from, &to).map_err(|e| io(&to, e))?;
        }
        let _ = fs::remove_dir_all(&self.stage);
        Ok(self.dest.clone())
    }
}

impl Drop for StagedOutput {
    fn drop(&mut self) {
        // Uncommitted (failed) runs leave no staging folder behind.
        let _ = fs::remove_dir_all(&self.stage);
    }
}
