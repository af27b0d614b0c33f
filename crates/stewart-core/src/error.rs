//! Error types, one per concern.

use thiserror::Error;

/// A parameter failed validation when a model or an option set was built.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid {field} = {value}: {reason}")]
#[non_exhaustive]
pub struct ParameterError {
    /// Name of the offending field, e.g. `platform_joints[3]` or `mass`.
    pub field: String,
    /// The value as given, formatted.
    pub value: String,
    /// What is wrong with it.
    pub reason: String,
}

/// Longest value quoted in full in a message [characters]; a longer one is
/// cut, with its length said, so that a huge input is not echoed back.
pub const MAX_QUOTED_VALUE: usize = 80;

impl ParameterError {
    pub fn new(field: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Self { field: field.into(), value: quoted(&value.to_string()), reason: reason.into() }
    }
}

/// `text`, or its first [`MAX_QUOTED_VALUE`] characters and its length; a
/// number written out in full digits (`1e300` as 301 of them) in exponent
/// form instead.
pub fn quoted(text: &str) -> String {
    if text.len() > 24
        && let Ok(v) = text.parse::<f64>()
        && v.is_finite()
    {
        return format!("{v:e}");
    }
    quoted_at(text, MAX_QUOTED_VALUE)
}

/// Longest message [characters] [`shorten`] lets through whole.
pub const MAX_MESSAGE: usize = 2000;

/// A message with every word (run of non-blank characters) longer than
/// [`MAX_QUOTED_VALUE`] cut as [`quoted`] cuts a value, and the whole cut at
/// [`MAX_MESSAGE`] characters: a huge input echoed by a parser (a file's
/// line, a command-line value) is not printed back whole.
pub fn shorten(text: &str) -> String {
    if text.len() <= MAX_QUOTED_VALUE {
        return text.to_string();
    }
    let mut out = String::new();
    let mut rest = text;
    while !rest.is_empty() {
        let word_end = rest.find(char::is_whitespace).unwrap_or(rest.len());
        let (word, tail) = rest.split_at(word_end);
        out.push_str(&quoted(word));
        let blank_end = tail.find(|c: char| !c.is_whitespace()).unwrap_or(tail.len());
        out.push_str(&tail[..blank_end]);
        rest = &tail[blank_end..];
    }
    quoted_at(&out, MAX_MESSAGE)
}

/// `text`, or its first `max` characters and its length.
fn quoted_at(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        text.to_string()
    } else {
        let head: String = text.chars().take(max).collect();
        format!("{head}… ({n} characters)")
    }
}

/// Reject a non-finite number.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() { Ok(value) } else { Err(ParameterError::new(field, value, "must be finite")) }
}

/// Reject a number that is not finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::new(field, value, "must be finite and > 0"))
    }
}

/// Data (a CSV or TOML file, or text read from one) could not be read: where
/// and why. Displays as `path:line:column: reason`, the column left out when
/// the whole line is at fault; `line L, column C: reason` for text from no file.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub struct DataError {
    /// the file the data came from, as the caller named it (empty for text from no file)
    pub path: String,
    /// 1-based line number
    pub line: usize,
    /// 1-based column (field) number, when one field is at fault
    pub column: Option<usize>,
    /// what is wrong
    pub reason: String,
}

impl DataError {
    /// An error at `line` (and `column`) of text from no file yet; see [`DataError::in_file`].
    /// The reason is [`shorten`]ed: a value it quotes from the data is cut when long.
    pub fn new(line: usize, column: Option<usize>, reason: impl Into<String>) -> Self {
        Self { path: String::new(), line, column, reason: shorten(&reason.into()) }
    }

    /// The same error, naming the file the text came from.
    pub fn in_file(self, path: impl Into<String>) -> Self {
        Self { path: quoted(&path.into()), ..self }
    }
}

impl std::fmt::Display for DataError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.path.is_empty(), self.column) {
            (false, Some(c)) => write!(f, "{}:{}:{c}: {}", self.path, self.line, self.reason),
            (false, None) => write!(f, "{}:{}: {}", self.path, self.line, self.reason),
            (true, Some(c)) => write!(f, "line {}, column {c}: {}", self.line, self.reason),
            (true, None) => write!(f, "line {}: {}", self.line, self.reason),
        }
    }
}

/// Forward kinematics failed; the pose it would have returned is not trusted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FkError {
    /// The iteration cap was reached before the length residual met the tolerance.
    #[error(
        "forward kinematics did not converge in {iterations} iterations (max length residual {residual:.3e} m); the lengths may be unreachable"
    )]
    NotConverged { iterations: u32, residual: f64 },
    /// The Jacobian became singular (or its pivot ratio passed the bound).
    #[error("forward kinematics met a singular Jacobian after {iterations} iterations (pivot ratio {condition:.3e})")]
    Singular { iterations: u32, condition: f64 },
    /// A measured length was NaN, infinite, not positive or longer than
    /// [`crate::kinematics::fk::MAX_LENGTH`].
    #[error("L{} length is {value:?} m: lengths must be finite, > 0 and at most {max:e} m", leg + 1, max = crate::kinematics::fk::MAX_LENGTH)]
    InvalidLength { leg: usize, value: f64 },
    /// The solve failed, and two lengths differ by more than their joints
    /// allow (`|l_i − l_j| > |a_i − a_j| + |b_i − b_j|`): no pose realises them.
    #[error(
        "L{} and L{} differ by {difference:.6} m, more than the {reach:.6} m their joints allow: no pose realises these lengths",
        legs[0] + 1,
        legs[1] + 1
    )]
    Unreachable { legs: [usize; 2], difference: f64, reach: f64 },
    /// Newton converged to an assembly mode other than the physical one
    /// (docs/model.md §4), also when restarted from the neutral pose.
    #[error(
        "forward kinematics reached only another assembly than the physical one (platform joints' centre {height:.6} m above the base joints' plane; the physical one is on the neutral pose's side, its platform tilted less than 90° from it)"
    )]
    OtherAssembly { iterations: u32, height: f64 },
    /// The initial guess was not finite.
    #[error("forward kinematics guess is not finite")]
    InvalidGuess,
}

/// Reject a number that is not finite and ≥ 0.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::new(field, value, "must be finite and >= 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut_in_messages() {
        let e = ParameterError::new("scenario", "x".repeat(50_000_000), "unknown");
        assert_eq!(e.value, format!("{}… (50000000 characters)", "x".repeat(MAX_QUOTED_VALUE)));
        // numbers that Display writes in full digits, huge or tiny, in exponent form
        assert_eq!(ParameterError::new("f", 1e308, "r").value, "1e308");
        assert_eq!(ParameterError::new("f", -1.25e-300, "r").value, "-1.25e-300");
        assert_eq!(ParameterError::new("f", 123456.789, "r").value, "123456.789");
        assert!(e.to_string().len() < 200);
        let short = "é".repeat(MAX_QUOTED_VALUE);
        assert_eq!(ParameterError::new("f", &short, "r").value, short);
        // a parser's message quoting a huge value keeps its other words and lines
        let huge = "y".repeat(50_000_000);
        let e = DataError::new(3, Some(1), format!("invalid type: string \"{huge}\", expected f64\nnext line"));
        assert_eq!(
            e.reason,
            format!("invalid type: string \"{}… (50000003 characters) expected f64\nnext line", "y".repeat(79))
        );
        assert_eq!(shorten("a short message"), "a short message");
        let many = "word ".repeat(1_000_000);
        assert!(shorten(&many).chars().count() < MAX_MESSAGE + 40);
    }
}
