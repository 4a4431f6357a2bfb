//! Input files, read and parsed once: [`InputFile`] holds the JSON object a
//! file is and says what kind of file it is ([`FileKind`], by its top-level
//! keys); the loaders type it from there ([`InputFile::typed`]) and never
//! read its text or its kind again.
//!
//! ```text
//!   text ─parse once─► InputFile { object } ─kind()─► Scenario (has `kind`) ─► the kind's loader types it
//!                                               ├──► Placement (has `roles`) ─► Placement ─► LoadedRun
//!                                               └──► Run (anything else) ─────► RunFile ──► LoadedRun
//! ```
//!
//! A file that is not a JSON object is refused at [`InputFile::parse`], with
//! the line and column of the syntax error. A schema error names its key
//! path and, as a file read straight into its type would, the line and
//! column in the text (the text is kept for that error path only).

use crate::error::MapError;
use s40_engine::json::KeyError;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// What a JSON input file is, by its top-level keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario (it has `kind`); the scenario loader checks which.
    Scenario,
    /// A placement (it has `roles`).
    Placement,
    /// A run file (anything else; its schema says what is missing).
    Run,
}

/// An input file, parsed: its name (as errors give it), its JSON object and
/// its text.
#[derive(Clone, Debug)]
pub struct InputFile {
    /// The file, as errors and titles name it.
    pub name: String,
    text: String,
    value: Value,
}

impl InputFile {
    /// Parse `text`, the file `name`: a JSON object, or a refusal naming the
    /// line and column of the syntax error.
    pub fn parse(name: &str, text: String) -> Result<InputFile, MapError> {
        let object = s40_engine::json::object(name, &text)?;
        Ok(InputFile { name: name.to_string(), text, value: Value::Object(object) })
    }

    /// What the file is, by its top-level keys.
    pub fn kind(&self) -> FileKind {
        if self.get("kind").is_some() {
            FileKind::Scenario
        } else if self.get("roles").is_some() {
            FileKind::Placement
        } else {
            FileKind::Run
        }
    }

    /// A top-level key's value.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.value.get(key)
    }

    /// Set a top-level key (a scenario's `placement`, a sweep's setting).
    pub fn set(&mut self, key: &str, value: Value) {
        self.value[key] = value;
    }

    /// The file typed as `T`; a schema error names its key path, line and column.
    pub fn typed<T: DeserializeOwned>(&self) -> Result<T, KeyError> {
        s40_engine::json::typed(&self.name, &self.text, &self.value)
    }

    /// The JSON value, with any key set since it was read.
    pub fn value(&self) -> &Value {
        &self.value
    }

    /// The JSON value, to set keys deeper than the top level.
    pub fn value_mut(&mut self) -> &mut Value {
        &mut self.value
    }
}
