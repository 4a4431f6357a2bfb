//! Reading JSON against a schema, and the refusal every file s40 reads
//! gives: the file, the failing key's path, and what is wrong
//! (profiles here; run files, placements and scenarios above).

use serde::de::DeserializeOwned;
use thiserror::Error;

/// A refusal that names its file and key: "file: `key`: message", or
/// "file: message" when the text is not JSON at all (the message then says
/// the line and column).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{file}: {}{message}", if key.is_empty() { String::new() } else { format!("`{key}`: ") })]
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

/// Parse `text` (named `file`) as `T`, a JSON object; a schema failure names
/// its key path. Nothing but whitespace may follow the object.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, KeyError> {
    // Every file s40 reads is an object; serde would take an array for a struct.
    if !text.trim_start().starts_with('{') {
        return Err(match serde_json::from_str::<serde::de::IgnoredAny>(text) {
            Err(e) => KeyError::new(file, "", format!("not valid JSON: {e}")),
            Ok(_) => KeyError::new(file, "", "expected a JSON object { ... }"),
        });
    }
    unique_keys(file, text)?;
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| match e.inner().is_syntax() || e.inner().is_eof() {
        true => match serde_json::from_str::<serde_json::Value>(text) {
            // Valid JSON after all: serde_json's reader reports some values of
            // the wrong type as syntax (a number or a list where an enum's
            // name goes, a list too long for a pair); typed from the parsed
            // value they say what they are, at their key.
            Ok(v) => match serde_path_to_error::deserialize::<_, T>(&v) {
                Err(typed) => KeyError::new(file, key_path(typed.path()), format!("{} (line {} column {})", typed.inner(), e.inner().line(), e.inner().column())),
                Ok(_) => KeyError::new(file, key_path(e.path()), e.inner().to_string()),
            },
            Err(_) => KeyError::new(file, "", format!("not valid JSON: {}", e.inner())),
        },
        false => KeyError::new(file, key_path(e.path()), e.inner().to_string()),
    })?;
    de.end().map_err(|e| KeyError::new(file, "", format!("not one JSON value: {e}")))?;
    Ok(value)
}

/// A key path as refusals name it; a missing field of the top-level object
/// has the path ".", which names no key.
fn key_path(p: &serde_path_to_error::Path) -> String {
    Some(p.to_string()).filter(|p| p != ".").unwrap_or_default()
}

/// Type `value` (the object `text`, named `file`, parsed) as `T`. A schema
/// failure names its key path and, from `text`, its line and column, as
/// [`parse`] gives them: the text is read again only on that error path.
pub fn typed<T: DeserializeOwned>(file: &str, text: &str, value: &serde_json::Value) -> Result<T, KeyError> {
    match serde_path_to_error::deserialize::<_, T>(value) {
        Ok(v) => Ok(v),
        Err(e) => Err(match parse::<T>(file, text) {
            Err(located) => located,
            // The value differs from the text (a key set since): its own error.
            Ok(_) => KeyError::new(file, key_path(e.path()), e.inner().to_string()),
        }),
    }
}

/// The JSON object `text` is, for looking at a field before the schema is
/// known; a syntax error names its line and column.
pub fn object(file: &str, text: &str) -> Result<serde_json::Map<String, serde_json::Value>, KeyError> {
    if text.trim_start().starts_with('{') {
        unique_keys(file, text)?;
    }
    match serde_json::from_str::<serde_json::Value>(text) {
        Ok(serde_json::Value::Object(m)) => Ok(m),
        Ok(_) => Err(KeyError::new(file, "", "expected a JSON object { ... }")),
        Err(e) => Err(KeyError::new(file, "", format!("not valid JSON: {e}"))),
    }
}

/// Refuse an object that gives a key twice, naming its path and line: a
/// parsed value keeps the last silently, a schema the first, so neither may
/// decide. Syntax errors are left to the parse that follows.
fn unique_keys(file: &str, text: &str) -> Result<(), KeyError> {
    use serde::de::DeserializeSeed;
    let mut de = serde_json::Deserializer::from_str(text);
    match (Keys { path: String::new() }).deserialize(&mut de) {
        Err(e) if e.is_data() => {
            let at = format!(" at line {} column {}", e.line(), e.column());
            let msg = e.to_string();
            let key = msg.strip_suffix(&at).unwrap_or(&msg).to_string();
            let last = key.rsplit(['.', ']']).next().unwrap_or(&key).to_string();
            Err(KeyError::new(file, key, format!("the key `{last}` is given twice (line {} column {})", e.line(), e.column())))
        }
        _ => Ok(()),
    }
}

/// Walks a JSON value; fails with the key path of the first key an object
/// gives twice.
struct Keys {
    path: String,
}

impl<'de> serde::de::DeserializeSeed<'de> for Keys {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Keys {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0;
        while seq.next_element_seed(Keys { path: format!("{}[{i}]", self.path) })?.is_some() {
            i += 1;
        }
        Ok(())
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = std::collections::HashSet::new();
        while let Some(k) = map.next_key::<String>()? {
            let path = if self.path.is_empty() { k.clone() } else { format!("{}.{k}", self.path) };
            if !seen.insert(k) {
                return Err(serde::de::Error::custom(path));
            }
            map.next_value_seed(Keys { path })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A key given twice is named with its path and line, at any depth.
    #[test]
    fn a_key_given_twice_is_refused() {
        let e = object("f.json", "{ \"a\": { \"b\": [ { \"c\": 1,\n \"c\": 2 } ] } }").unwrap_err();
        assert_eq!(e.to_string(), "f.json: `a.b[0].c`: the key `c` is given twice (line 2 column 4)");
        assert!(object("f.json", "{ \"a\": 1, \"b\": { \"a\": 2 } }").is_ok());
        #[derive(serde::Deserialize, Debug)]
        struct T {
            #[allow(dead_code)]
            a: u8,
        }
        assert_eq!(parse::<T>("f.json", "{ \"a\": 1, \"a\": 2 }").unwrap_err().key, "a");
    }
}
