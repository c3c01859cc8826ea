//! The one error of every options constructor in this crate: which field,
//! the value given, and what is allowed.

use thiserror::Error;

/// A field of an options struct out of its range.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{field} = {value}: allowed {allowed}")]
pub struct OptionsError {
    /// The field's name, as in the struct (`led_size`).
    pub field: &'static str,
    /// The value given, as written.
    pub value: String,
    /// What is allowed: a range with its unit, or a rule.
    pub allowed: String,
}

impl OptionsError {
    /// The error for `field` holding `value`, with what is allowed in words.
    pub fn new(field: &'static str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        OptionsError { field, value: value.to_string(), allowed: allowed.into() }
    }

    /// The message with the field as a command-line flag: `--led-size = 0.5: allowed ...`.
    pub fn as_flag(&self) -> String {
        format!("--{} = {}: allowed {}", self.field.replace('_', "-"), self.value, self.allowed)
    }
}

/// `Ok` when `ok`, else the error for `field`.
pub(crate) fn check(
    field: &'static str,
    value: impl std::fmt::Display,
    ok: bool,
    allowed: impl Into<String>,
) -> Result<(), OptionsError> {
    if ok { Ok(()) } else { Err(OptionsError::new(field, value, allowed)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_field_as_a_key_or_a_flag() {
        let e = check("led_size", 0.5, false, "[1, 200] pixels").unwrap_err();
        assert_eq!(e.to_string(), "led_size = 0.5: allowed [1, 200] pixels");
        assert_eq!(e.as_flag(), "--led-size = 0.5: allowed [1, 200] pixels");
        assert!(check("n", 3, true, "an integer >= 1").is_ok());
    }
}
