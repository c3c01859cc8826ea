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

/// Longest value quoted in a message, characters: a list of a million
/// entries is shown by its start.
pub const VALUE_EXCERPT: usize = 60;

/// `x` as a message shows it: as Rust prints it when that is short, in
/// exponent form (`1e300`) when it would run to many digits.
pub fn shown(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() > LONG_NUMBER { format!("{x:e}") } else { plain }
}

/// Numbers longer than this are shown in exponent form: beyond every whole
/// number of 64 bits (20 digits), so that those stay exact.
const LONG_NUMBER: usize = 24;

/// `text` with every number of more than 24 characters (1e308 written out)
/// shown as [`shown`] gives it.
pub fn short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        match word.parse::<f64>() {
            Ok(x) if word.len() > LONG_NUMBER => out.push_str(&shown(x)),
            _ => out.push_str(word),
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_ascii_digit() || (c == '.' || c == '-') {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

impl ParamError {
    /// An error for parameter `field` holding `value`, with the allowed range
    /// or set in words (`allowed`), as shown to the user; a value longer than
    /// [`VALUE_EXCERPT`] characters is cut, with its length in characters.
    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        // 1e300 prints as 301 digits: a number that long is shown as 1e300.
        let mut value = short_numbers(&value.to_string());
        let n = value.chars().count();
        if n > VALUE_EXCERPT {
            value = format!("{}... ({n} characters)", value.chars().take(VALUE_EXCERPT).collect::<String>());
        }
        ParamError { field: field.into(), value, allowed: short_numbers(&allowed.into()) }
    }

    /// Renames the field, e.g. to the name of a command-line flag.
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = field.into();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_quoted_by_their_start() {
        let long = format!("[{}]", vec!["1"; 100_000].join(", "));
        let e = ParamError::new("swarm.initial", &long, "N entries").to_string();
        assert!(e.len() < 150 && e.starts_with("swarm.initial = [1, 1, 1") && e.contains("(300000 characters)"), "{e}");
        assert_eq!(ParamError::new("model.lambda", 1.5, "[0, 1]").to_string(), "model.lambda = 1.5: allowed [0, 1]");
        assert_eq!(ParamError::new("walk.short_turn", 1e300, "x").value, "1e300");
        assert_eq!(ParamError::new("ir.range", 1e-300, "x").value, "1e-300");
        assert_eq!(shown(0.05), "0.05");
        assert_eq!(short_numbers("[0, 18446744073709551615]"), "[0, 18446744073709551615]");
        let allowed = format!("a number >= arena.bot_diameter = {} (cm)", 1e308);
        assert_eq!(ParamError::new("arena.radius", 60, allowed).allowed, "a number >= arena.bot_diameter = 1e308 (cm)");
    }
}
