use thiserror::Error;

/// A parameter outside its allowed range.
///
/// `field` is the dotted path of the parameter as it appears in a scenario file
/// (for example `model.sites.0.quality`), so the message can be shown as is.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value}: allowed {allowed}")]
pub struct ParamError {
    /// Dotted path of the parameter, e.g. `model.lambda`.
    pub field: String,
    /// The offending value, as the user wrote it (or close to it).
    pub value: String,
    /// The allowed range or set, in words.
    pub allowed: String,
}

impl ParamError {
    /// An error for parameter `field` holding `value`, with the allowed range
    /// or set in words (`allowed`), as shown to the user.
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        ParamError { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }

    /// Renames the field, e.g. to the name of a command-line flag.
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = field.into();
        self
    }
}
