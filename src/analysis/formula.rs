//! Model formulas in R/lme4 notation: `y ~ a * b + x + a:x + (1 | g)`.
//!
//! `a * b` expands to `a + b + a:b` (and `a*b*c` to every sub-interaction); terms are ordered
//! by interaction order as R orders them; `(1 | g)` adds a random intercept for `g`;
//! `- 1` or `+ 0` drops the intercept.

use crate::base::InputError;

/// A parsed formula.
#[derive(Debug, Clone, PartialEq)]
pub struct Formula {
    /// The response variable.
    pub response: String,
    /// Fixed-effect terms, each a list of variables (one for a main effect), R's order.
    pub terms: Vec<Vec<String>>,
    /// Whether the model has an intercept.
    pub intercept: bool,
    /// Grouping variable of a random intercept `(1 | g)`, if any.
    pub random_intercept: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    Num(String),
    Op(char),
}

fn lex(s: &str) -> Result<Vec<Tok>, String> {
    let mut out = Vec::new();
    let cs: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < cs.len() {
        let c = cs[i];
        if c.is_whitespace() {
            i += 1;
        } else if "~+*:()|-".contains(c) {
            out.push(Tok::Op(c));
            i += 1;
        } else if c.is_ascii_digit() {
            let st = i;
            while i < cs.len() && (cs[i].is_ascii_digit() || cs[i] == '.') {
                i += 1;
            }
            out.push(Tok::Num(cs[st..i].iter().collect()));
        } else if c.is_alphanumeric() || c == '_' || c == '.' {
            let st = i;
            while i < cs.len() && (cs[i].is_alphanumeric() || cs[i] == '_' || cs[i] == '.') {
                i += 1;
            }
            out.push(Tok::Ident(cs[st..i].iter().collect()));
        } else if c == '`' {
            let st = i + 1;
            i += 1;
            while i < cs.len() && cs[i] != '`' {
                i += 1;
            }
            if i >= cs.len() {
                return Err("unterminated backquote".into());
            }
            out.push(Tok::Ident(cs[st..i].iter().collect()));
            i += 1;
        } else {
            return Err(format!("unexpected character `{c}`"));
        }
    }
    Ok(out)
}

impl Formula {
    /// Parses `text`; errors name the formula as the field.
    pub fn parse(text: &str, file: &std::path::Path, field: &str) -> Result<Self, InputError> {
        Self::parse_str(text).map_err(|m| InputError::new(file, field, format!("cannot parse formula `{text}`: {m}")))
    }

    fn parse_str(text: &str) -> Result<Self, String> {
        let toks = lex(text)?;
        let tilde = toks.iter().position(|t| *t == Tok::Op('~')).ok_or("missing `~`")?;
        let response = match &toks[..tilde] {
            [Tok::Ident(r)] => r.clone(),
            _ => return Err("the left of `~` must be one variable".into()),
        };
        let rhs = &toks[tilde + 1..];
        if rhs.is_empty() {
            return Err("nothing right of `~`".into());
        }
        let mut intercept = true;
        let mut random = None;
        let mut terms: Vec<Vec<String>> = Vec::new();
        // Split on top-level '+' / '-'.
        let mut i = 0;
        let mut sign = '+';
        while i < rhs.len() {
            let start = i;
            let mut depth = 0;
            while i < rhs.len() {
                match rhs[i] {
                    Tok::Op('(') => depth += 1,
                    Tok::Op(')') => depth -= 1,
                    Tok::Op('+') | Tok::Op('-') if depth == 0 => break,
                    _ => {}
                }
                i += 1;
            }
            let chunk = &rhs[start..i];
            match chunk {
                [] if start == 0 && i < rhs.len() => {}
                [] => return Err("empty term".into()),
                [Tok::Num(n)] if n == "1" => intercept = sign == '+',
                [Tok::Num(n)] if n == "0" => intercept = false,
                [Tok::Op('('), Tok::Num(one), Tok::Op('|'), Tok::Ident(g), Tok::Op(')')] if one == "1" => {
                    if random.is_some() {
                        return Err("only one random intercept is supported".into());
                    }
                    random = Some(g.clone());
                }
                _ => {
                    if sign == '-' {
                        return Err("only `- 1` may be subtracted".into());
                    }
                    for t in expand(chunk)? {
                        if !terms.contains(&t) {
                            terms.push(t);
                        }
                    }
                }
            }
            if i < rhs.len() {
                sign = match rhs[i] {
                    Tok::Op(c) => c,
                    _ => '+',
                };
                i += 1;
                if i >= rhs.len() {
                    return Err(format!("dangling `{sign}`"));
                }
            }
        }
        // R orders terms by interaction order, stable within an order.
        terms.sort_by_key(|t| t.len());
        Ok(Self { response, terms, intercept, random_intercept: random })
    }

    /// Every variable the formula uses (response, predictors, grouping).
    pub fn variables(&self) -> Vec<String> {
        let mut v = vec![self.response.clone()];
        for t in &self.terms {
            for x in t {
                if !v.contains(x) {
                    v.push(x.clone());
                }
            }
        }
        if let Some(g) = &self.random_intercept {
            if !v.contains(g) {
                v.push(g.clone());
            }
        }
        v
    }

    /// The formula without `term` (for backward elimination).
    pub fn without(&self, term: &[String]) -> Self {
        Self { terms: self.terms.iter().filter(|t| t.as_slice() != term).cloned().collect(), ..self.clone() }
    }

    /// R notation of this formula.
    pub fn to_r(&self) -> String {
        let mut parts: Vec<String> = self.terms.iter().map(|t| t.join(":")).collect();
        if !self.intercept {
            parts.insert(0, "0".into());
        }
        if let Some(g) = &self.random_intercept {
            parts.push(format!("(1 | {g})"));
        }
        if parts.is_empty() {
            parts.push("1".into());
        }
        format!("{} ~ {}", self.response, parts.join(" + "))
    }
}

/// Expands a product term (`a*b:c`) into its terms.
fn expand(chunk: &[Tok]) -> Result<Vec<Vec<String>>, String> {
    // Factors separated by '*'; each factor is ':'-joined variables.
    let mut factors: Vec<Vec<String>> = vec![Vec::new()];
    let mut expect_var = true;
    for t in chunk {
        match (t, expect_var) {
            (Tok::Ident(v), true) => {
                factors.last_mut().expect("non-empty").push(v.clone());
                expect_var = false;
            }
            (Tok::Op(':'), false) => expect_var = true,
            (Tok::Op('*'), false) => {
                factors.push(Vec::new());
                expect_var = true;
            }
            (Tok::Op('(') | Tok::Op(')'), _) => return Err("parentheses are only supported as `(1 | group)`".into()),
            (tok, _) => return Err(format!("unexpected {tok:?}")),
        }
    }
    if expect_var {
        return Err("a term ends with an operator".into());
    }
    let mut out: Vec<Vec<String>> = Vec::new();
    for mask in 1u32..(1 << factors.len()) {
        let mut t: Vec<String> = Vec::new();
        for (k, f) in factors.iter().enumerate() {
            if mask & (1 << k) != 0 {
                for v in f {
                    if !t.contains(v) {
                        t.push(v.clone());
                    }
                }
            }
        }
        out.push(t);
    }
    out.sort_by_key(|t| t.len());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(f: &str) -> Vec<String> {
        Formula::parse_str(f).unwrap().terms.iter().map(|t| t.join(":")).collect()
    }

    #[test]
    fn expansion_and_order_follow_r() {
        assert_eq!(terms("y ~ a * b"), ["a", "b", "a:b"]);
        assert_eq!(terms("y ~ a*b*c"), ["a", "b", "c", "a:b", "a:c", "b:c", "a:b:c"]);
        assert_eq!(terms("y ~ x + a:b + a"), ["x", "a", "a:b"]);
        let f = Formula::parse_str("grasp_success ~ algorithm + (1 | environment)").unwrap();
        assert_eq!(f.random_intercept.as_deref(), Some("environment"));
        assert!(f.intercept);
        assert!(!Formula::parse_str("y ~ x - 1").unwrap().intercept);
        assert_eq!(Formula::parse_str("y ~ a*b").unwrap().without(&["a".into(), "b".into()]).to_r(), "y ~ a + b");
    }

    #[test]
    fn errors_are_reported() {
        for bad in ["y a", "~ a", "y ~", "y ~ a +", "y ~ (a | g)", "y ~ a * ", "y ~ a $ b"] {
            assert!(Formula::parse_str(bad).is_err(), "{bad}");
        }
    }
}
