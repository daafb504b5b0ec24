//! Reading the TOML files of the core (vehicles, scenarios) with errors that carry the file,
//! the line and column, and the dotted path of the offending key.

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue, Deserializer, ValueDeserializer};
use toml::Spanned;

use crate::error::{Error, Location, Result};

/// A parsed document with the byte spans of its keys and values.
pub struct Document<'a> {
    pub file: &'a str,
    pub text: &'a str,
    pub root: Spanned<DeTable<'a>>,
}

impl<'a> Document<'a> {
    pub fn parse(text: &'a str, file: &'a str) -> Result<Document<'a>> {
        let root = DeTable::parse(text).map_err(|e| syntax_error(file, text, &e))?;
        Ok(Document { file, text, root })
    }

    /// Where `field` (a dotted path, `[i]` indices allowed) is given in the file: its value's
    /// line and column, or the deepest enclosing key found, or the file alone.
    pub fn locate(&self, field: &str) -> Location {
        let mut table = self.root.get_ref();
        let mut best = None;
        for part in field.split('.').map(|p| p.split('[').next().unwrap_or(p)) {
            let Some(value) = table.get(part) else { break };
            best = Some(value.span().start);
            match value.get_ref() {
                DeValue::Table(t) => table = t,
                _ => break,
            }
        }
        match best {
            Some(offset) => Location::at_offset(self.file, self.text, offset),
            None => Location::file(self.file),
        }
    }

    /// Deserialize the whole document into `T` (unknown keys and wrong types are errors).
    pub fn deserialize<T: DeserializeOwned>(&self, table: Spanned<DeTable<'a>>, prefix: &str) -> Result<T> {
        let de = Deserializer::from(table);
        serde_path_to_error::deserialize(de).map_err(|e| self.serde_error(e, prefix))
    }

    /// Deserialize one value (a sub-table taken out of the document) into `T`.
    pub fn deserialize_value<T: DeserializeOwned>(&self, value: Spanned<DeValue<'a>>, prefix: &str) -> Result<T> {
        let de = ValueDeserializer::from(value);
        serde_path_to_error::deserialize(de).map_err(|e| self.serde_error(e, prefix))
    }

    fn serde_error(&self, e: serde_path_to_error::Error<toml::de::Error>, prefix: &str) -> Error {
        let path = join(prefix, &e.path().to_string());
        let inner = e.inner();
        let at = match inner.span() {
            Some(span) => Location::at_offset(self.file, self.text, span.start),
            None => self.locate(&path),
        };
        let field = (!path.is_empty() && path != ".").then(|| strip_index(&path));
        Error::Parse { at, field, message: inner.message().trim().to_string() }
    }
}

/// `prefix.path`, without empty parts.
fn join(prefix: &str, path: &str) -> String {
    let path = if path == "." { "" } else { path };
    match (prefix.is_empty(), path.is_empty()) {
        (true, _) => path.to_string(),
        (false, true) => prefix.to_string(),
        (false, false) => format!("{prefix}.{path}"),
    }
}

/// The field of a path to an array element: `gains_h[2]` -> `gains_h`.
pub fn strip_index(path: &str) -> String {
    match path.find('[') {
        Some(i) => path[..i].to_string(),
        None => path.to_string(),
    }
}

fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> Error {
    let at = match e.span() {
        Some(span) => Location::at_offset(file, text, span.start),
        None => Location::file(file),
    };
    Error::Parse { at, field: None, message: format!("TOML syntax error: {}", e.message().trim()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_are_one_based_lines_and_columns() {
        let text = "a = 1\n[t]\nkey = 2\n";
        let doc = Document::parse(text, "f.toml").unwrap();
        let loc = doc.locate("t.key");
        assert_eq!((loc.line, loc.column), (Some(3), Some(7)));
        assert_eq!(doc.locate("missing").line, None);
        assert_eq!(doc.locate("t.missing").line, Some(2));
    }

    #[test]
    fn syntax_errors_carry_their_line() {
        let Err(Error::Parse { at, .. }) = Document::parse("a = 1\nb = = 2\n", "f.toml") else { panic!() };
        assert_eq!((at.file.as_str(), at.line), ("f.toml", Some(2)));
    }
}
