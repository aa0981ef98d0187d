//! Writing results: the output folder (files written atomically) and JSON on stdout.

use std::io::Write;
use std::path::{Path, PathBuf};

use dualloops::mesh::io::write_atomic;
use dualloops::report::Report;
use serde::Serialize;

use crate::error::CliError;

/// The output folder of a run.
pub struct OutputDir {
    path: PathBuf,
}

impl OutputDir {
    /// Creates the folder (and its parents) if needed.
    pub fn create(path: &Path) -> Result<OutputDir, CliError> {
        std::fs::create_dir_all(path).map_err(|source| CliError::Output {
            path: path.to_owned(),
            source,
        })?;
        Ok(OutputDir {
            path: path.to_owned(),
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `name` in the folder atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), CliError> {
        let path = self.path.join(name);
        write_atomic(&path, bytes).map_err(|source| CliError::Output { path, source })
    }

    /// Writes `report.json`.
    pub fn write_report(&self, report: &Report) -> Result<(), CliError> {
        let mut bytes = serde_json::to_vec_pretty(report).map_err(|e| CliError::Output {
            path: self.path.join("report.json"),
            source: e.into(),
        })?;
        bytes.push(b'\n');
        self.write("report.json", &bytes)
    }
}

/// Prints `value` as pretty JSON on stdout. A closed pipe (e.g. `| head`) is not an
/// error worth a message.
pub fn print_json(value: &impl Serialize) -> Result<(), CliError> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = serde_json::to_writer_pretty(&mut out, value)
        .map_err(std::io::Error::from)
        .and_then(|()| writeln!(out));
    match result {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::Output {
            path: "<stdout>".into(),
            source: e,
        }),
        _ => Ok(()),
    }
}
