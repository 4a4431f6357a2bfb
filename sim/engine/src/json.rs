//! Reading JSON against a schema, and the refusal every file s40 reads
//! gives: the file, the failing key's path, and what is wrong
//! (profiles here; run files, placements and scenarios above).

use serde::de::DeserializeOwned;
use thiserror::Error;

/// A refusal that names its file and key: "file: `key`: message".
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{file}: `{key}`: {message}")]
pub struct KeyError {
    /// The file.
    pub file: String,
    /// Key path, e.g. `roles.pe3.ports.succ`.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl KeyError {
    /// A refusal of `key` in `file`.
    pub fn new(file: &str, key: impl Into<String>, message: impl Into<String>) -> KeyError {
        KeyError { file: file.to_string(), key: key.into(), message: message.into() }
    }
}

/// Parse `text` (named `file`) as `T`; a schema failure names its key path.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, KeyError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| KeyError::new(file, e.path().to_string(), e.inner().to_string()))
}
