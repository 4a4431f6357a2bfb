//! Reading JSON against a schema with the failing key's path, for every
//! file s40 reads (profiles here; run files, placements and scenarios above).

use serde::de::DeserializeOwned;

/// Where a document failed its schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaFailure {
    /// Key path, e.g. `roles.pe3.ports.succ`.
    pub path: String,
    /// What serde said.
    pub message: String,
}

/// Parse `text` as `T`, naming the failing key path on error.
pub fn parse<T: DeserializeOwned>(text: &str) -> Result<T, SchemaFailure> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| SchemaFailure { path: e.path().to_string(), message: e.inner().to_string() })
}
