//! TOML parsing with errors that name the file and the field (a dotted key path).

use std::path::Path;

use super::error::InputError;

/// Parses TOML text into `T`, turning any error into an [`InputError`] that names the key
/// (a dotted path such as `planner.epsilon_deg`, or `syntax` with a line number).
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, InputError> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.message().replace('\n', " ");
        let named = field_from_toml_message(&msg);
        let parent = if at.is_empty() || at == "." { None } else { Some(at) };
        let field = match (parent, named) {
            (Some(p), Some(n)) if p == n || p.ends_with(&format!(".{n}")) => p,
            (Some(p), Some(n)) => format!("{p}.{n}"),
            (Some(p), None) => p,
            (None, Some(n)) => n,
            (None, None) => "syntax".to_string(),
        };
        let line = inner.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let msg = match line {
            Some(l) => format!("{msg} (line {l})"),
            None => msg,
        };
        InputError::new(path, field, msg)
    })
}

/// The key named in a serde message such as "missing field `q_goal_deg`", if any.
fn field_from_toml_message(msg: &str) -> Option<String> {
    let named = ["missing field", "unknown field", "duplicate field"];
    if !named.iter().any(|p| msg.starts_with(p)) {
        return None;
    }
    let start = msg.find('`')? + 1;
    let end = start + msg[start..].find('`')?;
    Some(msg[start..end].to_string())
}
