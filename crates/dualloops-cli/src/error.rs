//! The CLI's errors, each with its exit code of `CONTRACT.md`.

use std::path::PathBuf;

use dualloops::mesh::SurfaceError;
use dualloops::mesh::io::LoadError;

/// Everything that ends a run early.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The input file could not be read or is not a valid surface (exit 2).
    #[error("{}: {source}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: LoadError,
    },
    /// The surface is valid but not suitable for the command (exit 2).
    #[error("{name}: {source}")]
    Surface {
        /// The file or built-in surface.
        name: String,
        /// What is missing.
        source: SurfaceError,
    },
    /// A stage could not finish (exit 1).
    #[error("the {stage} stage failed: {message}")]
    Stage {
        /// Which stage.
        stage: &'static str,
        /// Why.
        message: String,
    },
    /// The time limit passed (exit 1): nothing was written.
    #[error("the {stage} stage {message}; no files were written")]
    Stopped {
        /// The stage it was in.
        stage: &'static str,
        /// Why, and what the stage had done.
        message: String,
    },
    /// An output file could not be written (exit 1).
    #[error("cannot write {}: {source}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl CliError {
    /// The CLI's error for one of the library's pipeline on the surface `name`: a
    /// surface unfit for the layout is the user's (exit 2), a failed stage is not.
    /// A failure on one component of several is of the same kind as the component's,
    /// with the component named in the message.
    pub fn of_layout(name: &str, e: dualloops::Error) -> CliError {
        match e {
            dualloops::Error::Surface(source) => CliError::Surface {
                name: name.to_owned(),
                source,
            },
            e if matches!(e.root(), dualloops::Error::Stopped { .. }) => CliError::Stopped {
                stage: e.stage().unwrap_or("setup"),
                message: e.message(),
            },
            e => CliError::Stage {
                stage: e.stage().unwrap_or("setup"),
                message: e.message(),
            },
        }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input { .. } | CliError::Surface { .. } => 2,
            CliError::Stage { .. } | CliError::Stopped { .. } | CliError::Output { .. } => 1,
        }
    }
}
