//! Resolving the INPUT argument: a file, or the built-in demo surface.

use std::path::Path;
use std::time::Instant;

use dualloops::TriMesh;
use dualloops::mesh::{Repairs, io, shapes};

use crate::error::CliError;

/// A loaded, validated input surface.
pub struct Surface {
    /// The path as given, or the demo surface's name.
    pub name: String,
    /// The surface.
    pub mesh: TriMesh,
    /// What validation repaired.
    pub repairs: Repairs,
    /// Seconds spent reading and validating.
    pub load_seconds: f64,
}

/// Loads `path`, or builds the demo surface when there is none.
pub fn load(path: Option<&Path>) -> Result<Surface, CliError> {
    let start = Instant::now();
    let (name, mesh, repairs) = match path {
        Some(path) => {
            let loaded = io::load(path).map_err(|source| CliError::Input {
                path: path.to_owned(),
                source,
            })?;
            (path.display().to_string(), loaded.mesh, loaded.repairs)
        }
        None => (
            shapes::demo_name().to_owned(),
            shapes::demo(),
            Repairs::default(),
        ),
    };
    Ok(Surface {
        name,
        mesh,
        repairs,
        load_seconds: start.elapsed().as_secs_f64(),
    })
}
