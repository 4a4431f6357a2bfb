//! [`ScenarioError`]: why a scenario could not run.

use thiserror::Error;

/// A refused scenario or input. Nothing was written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// JSON that does not fit the schema, or a value the scenario cannot
    /// use; names the file and the key.
    #[error(transparent)]
    Key(#[from] s40_engine::json::KeyError),
    /// An image that could not be read or decoded.
    #[error("{}{path}: {message}", at.as_ref().map(|(f, k)| format!("{f}: `{k}`: ")).unwrap_or_default())]
    Image {
        /// The image file.
        path: String,
        /// What went wrong.
        message: String,
        /// The scenario file and key that name the image, when known.
        at: Option<(String, String)>,
    },
    /// The placement was refused.
    #[error(transparent)]
    Map(#[from] s40_mapping::MapError),
}
