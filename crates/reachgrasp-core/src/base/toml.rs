//! TOML parsing with errors that name the file and the field (a dotted key path).

use std::path::Path;

use super::error::InputError;

/// Parses TOML text into `T`, turning any error into an [`InputError`] that names the key
/// (a dotted path such as `planner.epsilon_deg`, or `syntax` with a line number).
///
/// Every number in the file must be finite: TOML's `nan` and `inf` are rejected with the key
/// Reads and parses the TOML file at `path` (`what` names it in the error: "cannot read
/// `what`: …"): the one loader of every TOML input, so every file gets the same checks.
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T, InputError> {
    parse_toml(path, &super::fs::read_input(path, what)?)
}

/// that holds them, wherever they appear.
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, InputError> {
    if let Ok(v) = text.parse::<toml::Table>() {
        if let Some((at, x)) = non_finite(&toml::Value::Table(v), String::new()) {
            return Err(InputError::new(path, at, format!("must be a finite number, got {x}")));
        }
    }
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

/// The dotted key of the first non-finite float under `v`, with its value.
fn non_finite(v: &toml::Value, at: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some((at, *x)),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| non_finite(v, if at.is_empty() { k.clone() } else { format!("{at}.{k}") })),
        toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| non_finite(v, format!("{at}[{i}]"))),
        _ => None,
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[allow(dead_code)]
    struct T {
        a: f64,
        b: Vec<f64>,
    }

    #[test]
    fn non_finite_numbers_are_named() {
        let p = Path::new("x.toml");
        let e = parse_toml::<T>(p, "a = 1.0\nb = [1.0, nan]\n").unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("b[1]", "must be a finite number, got NaN"));
        let e = parse_toml::<T>(p, "a = -inf\nb = []\n").unwrap_err();
        assert_eq!(e.field, "a");
        assert_eq!(parse_toml::<T>(p, "a = 2.5\nb = [1e300]\n").unwrap().a, 2.5);
    }
}
