//! The model file's TOML with its spans: positions for errors and the typed
//! readers (tables, strings, numbers, intervals) every section uses.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::Position;
use super::lower::Scope;
use crate::DynamicsError;
use crate::error::shown;
use crate::expr;
use crate::program::Builder;

/// The text being parsed, for positions in errors.
pub(super) struct Doc<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
    /// Parameters set from outside the file (`--param NAME=VALUE`).
    pub(super) overrides: &'a [(String, f64)],
}

pub(super) type Value<'i> = Spanned<DeValue<'i>>;

impl Doc<'_> {
    pub(super) fn position(&self, offset: usize) -> Position {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Position {
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
        }
    }

    pub(super) fn error(&self, offset: usize, reason: impl Into<String>) -> DynamicsError {
        let at = self.position(offset);
        DynamicsError::ModelFile {
            file: self.file.to_string(),
            line: at.line,
            column: at.column,
            reason: reason.into(),
        }
    }

    /// Offset of a string value's first character of content (past its quotes).
    pub(super) fn content_start(&self, value: &Value<'_>) -> usize {
        let start = value.span().start;
        let rest = &self.text[start.min(self.text.len())..];
        if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
            let after = &rest[3..];
            start
                + 3
                + if after.starts_with("\r\n") {
                    2
                } else {
                    usize::from(after.starts_with('\n'))
                }
        } else if rest.starts_with('"') || rest.starts_with('\'') {
            start + 1
        } else {
            start
        }
    }

    /// Offset in the file of byte `offset` of the content of the string value
    /// whose content starts at `base`: in a basic string an escape (`\t`,
    /// `\u00e9`) or a line-ending backslash is longer in the file than in the value.
    pub(super) fn at(&self, base: usize, offset: usize) -> usize {
        let base = base.min(self.text.len());
        let basic = self.text[..base].trim_end_matches(['\n', '\r']).ends_with('"');
        if !basic {
            return base + offset;
        }
        let raw = &self.text.as_bytes()[base..];
        let (mut i, mut decoded) = (0, 0);
        while i < raw.len() {
            let escape = raw[i] == b'\\';
            if escape && matches!(raw.get(i + 1), Some(b' ' | b'\t' | b'\r' | b'\n')) {
                // A line-ending backslash: it and the blanks after it are not in the value.
                i += 1;
                while i < raw.len() && matches!(raw[i], b' ' | b'\t' | b'\r' | b'\n') {
                    i += 1;
                }
                continue;
            }
            if decoded >= offset {
                break;
            }
            if !escape {
                // Bytes outside escapes are the value's bytes.
                i += 1;
                decoded += 1;
                continue;
            }
            let digits = match raw.get(i + 1) {
                Some(b'x') => 2,
                Some(b'u') => 4,
                Some(b'U') => 8,
                _ => 0,
            };
            let hex = std::str::from_utf8(&raw[(i + 2).min(raw.len())..(i + 2 + digits).min(raw.len())]).unwrap_or("");
            let width = u32::from_str_radix(hex, 16)
                .ok()
                .and_then(char::from_u32)
                .map_or(1, char::len_utf8);
            i += 2 + digits;
            decoded += if digits == 0 { 1 } else { width };
        }
        while !self.text.is_char_boundary((base + i).min(self.text.len())) {
            i += 1;
        }
        (base + i).min(self.text.len())
    }

    pub(super) fn table<'a, 'i>(&self, value: &'a Value<'i>, what: &str) -> Result<&'a DeTable<'i>, DynamicsError> {
        match value.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(self.error(value.span().start, format!("{what} must be a table"))),
        }
    }

    pub(super) fn string<'a>(&self, value: &'a Value<'_>, what: &str) -> Result<&'a str, DynamicsError> {
        match value.get_ref() {
            DeValue::String(s) => Ok(s),
            _ => Err(self.error(value.span().start, format!("{what} must be a string"))),
        }
    }

    /// Rejects keys of `table` outside `allowed`.
    pub(super) fn known_keys(&self, table: &DeTable<'_>, allowed: &[&str], what: &str) -> Result<(), DynamicsError> {
        for key in table.keys() {
            if !allowed.contains(&key.get_ref().as_ref()) {
                return Err(self.error(
                    key.span().start,
                    format!(
                        "unknown key `{}` in {what} (expected one of {})",
                        shown(key.get_ref()),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A number: a TOML integer or float, or a string holding a constant
    /// expression (`"pi / 2"`, `"8/3"`); it must be finite.
    pub(super) fn number(&self, value: &Value<'_>, what: &str) -> Result<f64, DynamicsError> {
        let at = value.span().start;
        let v = match value.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix()).map(|v| v as f64).ok(),
            DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
            DeValue::String(s) => {
                let base = self.content_start(value);
                let e = expr::parse(s).map_err(|e| self.error(self.at(base, e.span.start), e.message))?;
                let mut b = Builder::default();
                let id = self.lower(&mut b, &e, &Scope::constants(), base)?;
                match b.constant_of(id) {
                    Some(c) => Some(c),
                    None => return Err(self.error(base, format!("{what} must be a constant expression"))),
                }
            }
            _ => return Err(self.error(at, format!("{what} must be a number"))),
        };
        match v {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(at, format!("{what} must be a finite number"))),
        }
    }

    pub(super) fn numbers(&self, value: &Value<'_>, what: &str) -> Result<Vec<f64>, DynamicsError> {
        match value.get_ref() {
            DeValue::Array(items) => items.iter().map(|v| self.number(v, what)).collect(),
            _ => Err(self.error(value.span().start, format!("{what} must be a list of numbers"))),
        }
    }

    pub(super) fn pair(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let v = self.numbers(value, what)?;
        match v[..] {
            [a, b] => Ok((a, b)),
            _ => Err(self.error(
                value.span().start,
                format!("{what} must be two numbers, [first, second]; got {}", v.len()),
            )),
        }
    }

    /// `normal = [mean, sd]` with sd ≥ 0.
    pub(super) fn normal(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let (m, s) = self.pair(value, &format!("{what}.normal"))?;
        if s < 0.0 {
            return Err(self.error(value.span().start, format!("{what}: a standard deviation must be ≥ 0")));
        }
        Ok((m, s))
    }

    /// `uniform = [lo, hi]` with lo ≤ hi and a finite width.
    pub(super) fn uniform(&self, value: &Value<'_>, what: &str) -> Result<(f64, f64), DynamicsError> {
        let (lo, hi) = self.pair(value, &format!("{what}.uniform"))?;
        if lo > hi {
            return Err(self.error(value.span().start, format!("{what}: uniform needs lo ≤ hi")));
        }
        if !(hi - lo).is_finite() {
            return Err(self.error(
                value.span().start,
                format!("{what}: uniform [lo, hi] is too wide (hi − lo overflows)"),
            ));
        }
        Ok((lo, hi))
    }
}
