//! What a scenario reads: whether a key changes what any robot does, so that
//! a sweep axis (or a `--set`) no robot's program reads is caught instead of
//! relabelling identical runs. At the kilobots level the model is read by
//! the Rust bee alone, the walk by the Rust bee and walk, and
//! `decision.max_distance` by the Rust bee; a C program reads its defines,
//! which a tie (`LAMBDA = "model.lambda * 100"`) can make read a key.
//! `model.sites.J.quality` also names the best site for the statistics, but
//! a change there alone would only relabel the same runs.

use std::collections::BTreeMap;
use std::path::Path;

use kilobee_kilobots::params::{ControllerKind, IrModel};

use super::{Level, Scenario, tie};

/// The channel model a key belongs to, for keys one model alone reads.
fn channel_of(path: &str) -> Option<IrModel> {
    const ROBOT: [&str; 13] = [
        "ir.jitter",
        "ir.peak",
        "ir.peak_spread",
        "ir.reach",
        "ir.softness",
        "ir.tx_spread",
        "ir.rx_spread",
        "ir.distance_bias",
        "ir.calibration_spread",
        "ir.signal_noise",
        "ir.falloff",
        "robot.clock_spread",
        "robot.serial_baud",
    ];
    if ROBOT.contains(&path) {
        Some(IrModel::Robot)
    } else if path == "ir.success" || path == "ir.distance_noise" {
        Some(IrModel::Ideal)
    } else {
        None
    }
}

/// A define a key could be swept through instead: its name, the field to
/// sweep and the factor from the key's value to the define's.
struct Suggestion {
    name: String,
    field: String,
    scale: f64,
}

impl Scenario {
    /// Whether some robot reads the key at dotted `path` (every key does
    /// below the kilobots level).
    ///
    /// # Errors
    ///
    /// A message saying that no robot reads it, what the robots run, and
    /// what to sweep instead (a define of their C program, or a tie of that
    /// define to the key).
    pub fn reads(&self, path: &str) -> Result<(), String> {
        if self.is_read(path) { Ok(()) } else { Err(self.unread(path)) }
    }

    /// Whether some robot reads `path`, without the message of [`Scenario::reads`].
    pub(crate) fn is_read(&self, path: &str) -> bool {
        if self.level != Level::Kilobots {
            return true;
        }
        if channel_of(path).is_some_and(|m| m != self.kilobots.ir.model) {
            return false;
        }
        let readers: &[ControllerKind] = match path.split('.').next().unwrap_or("") {
            "model" => &[ControllerKind::Bee],
            "walk" => &[ControllerKind::Bee, ControllerKind::Walk],
            _ if path == "decision.max_distance" => &[ControllerKind::Bee],
            _ if path.starts_with("decision.defines.") => &[ControllerKind::C],
            _ => return true,
        };
        self.groups.iter().any(|g| readers.contains(&g.controller)) || self.tied_to(path)
    }

    /// Whether a define of a C group is tied to `path` or a key under it.
    fn tied_to(&self, path: &str) -> bool {
        let under = |t: &str| t == path || t.strip_prefix(path).is_some_and(|rest| rest.starts_with('.'));
        self.groups
            .iter()
            .filter(|g| g.source.is_some())
            .any(|g| g.defines.values().any(|d| tie::parse(d).ok().flatten().is_some_and(|t| under(&t.path))))
    }

    /// The message of a key no robot reads.
    fn unread(&self, path: &str) -> String {
        if let Some(model) = channel_of(path).filter(|&m| m != self.kilobots.ir.model) {
            let (name, other) = match model {
                IrModel::Robot => ("robot", "ideal"),
                IrModel::Ideal => ("ideal", "robot"),
            };
            return format!(
                "only the {name} channel model reads it, and this scenario runs the {other} one (set ir.model = \"{name}\")"
            );
        }
        let c: Vec<String> = {
            let mut files: Vec<String> =
                self.groups.iter().filter_map(|g| g.source.as_ref()).map(|s| shown_files(&s.files)).collect();
            files.dedup();
            files
        };
        let mut runs: Vec<String> = Vec::new();
        match c.len() {
            0 => {}
            1 => runs.push(format!("the C program {}", c[0])),
            _ => runs.push(format!("the C programs {}", c.join(" and "))),
        }
        if self.groups.iter().any(|g| g.controller == ControllerKind::Walk) {
            runs.push("the Rust walk (controller = \"walk\")".into());
        }
        let mut message = format!("no robot reads it (robots run {}", runs.join(" and "));
        if path.starts_with("decision.defines.") {
            return message + "): a define reaches C programs only (controller = \"c\")";
        }
        if c.is_empty() {
            return message + ")";
        }
        message.push_str(", which takes its defines)");
        match self.suggest(path) {
            Some(s) => {
                let tie = if s.scale == 1.0 { path.to_string() } else { format!("{path} * {}", s.scale) };
                message.push_str(&format!(": sweep {}, or tie the define to it: {} = \"{tie}\"", s.field, s.name));
            }
            None => message.push_str(&format!(
                ": sweep the program's define instead (decision.defines.NAME), or tie the define to it: NAME = \"{path} * FACTOR\""
            )),
        }
        message
    }

    /// The define of a C group most likely to hold the key's value: a
    /// define of the scenario or a `#define` of the program's files whose
    /// value is the key's times 1, 10, 100 or 1000, preferring names that
    /// contain the key's last word (`LAMBDA`) or end in its site's number.
    fn suggest(&self, path: &str) -> Option<Suggestion> {
        let x = tie::lookup(&self.to_table(), path).and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))?;
        let word = path.rsplit('.').next().unwrap_or("").to_ascii_uppercase();
        let site = path.strip_prefix("model.sites.").and_then(|r| r.split('.').next()?.parse::<usize>().ok());
        let mut best: Option<(i32, Suggestion)> = None;
        for (g, group) in self.groups.iter().enumerate() {
            let Some(source) = &group.source else { continue };
            for (name, value) in candidates(&source.defines, &source.files) {
                let scale = [1.0, 10.0, 100.0, 1000.0].into_iter().find(|s| x != 0.0 && (x * s).round() == value);
                let mut score = i32::from(scale.is_some()) * 2 + i32::from(name.contains(&word)) * 2;
                if let Some(j) = site {
                    let digit = name.chars().next_back().and_then(|c| c.to_digit(10));
                    score += match digit {
                        Some(d) if d as usize == j + 1 => 1,
                        Some(_) => -2,
                        None => 0,
                    };
                }
                if score < 2 || best.as_ref().is_some_and(|b| b.0 >= score) {
                    continue;
                }
                let field = match self.grouped && !self.kilobots.decision.defines.contains_key(&name) {
                    true => format!("group.{g}.defines.{name}"),
                    false => format!("decision.defines.{name}"),
                };
                let scale = scale.unwrap_or(1.0);
                best = Some((score, Suggestion { name, field, scale }));
            }
        }
        best.map(|b| b.1)
    }
}

/// Numeric defines of a program: the scenario's (rendered), then the
/// `#define NAME NUMBER` lines of its files (defaults the scenario may not
/// list), each name once.
fn candidates(defines: &[(String, String)], files: &[std::path::PathBuf]) -> Vec<(String, f64)> {
    let number = |v: &str| v.trim_end_matches(['U', 'L', 'u', 'l']).parse::<f64>().ok();
    let mut found: BTreeMap<String, f64> = BTreeMap::new();
    for (name, value) in defines {
        if let Some(v) = number(value) {
            found.insert(name.clone(), v);
        }
    }
    for text in files.iter().filter_map(|f| std::fs::read_to_string(f).ok()) {
        for line in text.lines() {
            let mut words = line.trim().strip_prefix("#define").unwrap_or("").split_whitespace();
            if let (Some(name), Some(v)) = (words.next(), words.next().and_then(number)) {
                found.entry(name.to_string()).or_insert(v);
            }
        }
    }
    found.into_iter().collect()
}

/// Program files for a message: relative to the working directory when
/// inside it.
fn shown_files(files: &[std::path::PathBuf]) -> String {
    let cwd = std::env::current_dir().ok();
    let show = |f: &Path| match cwd.as_deref().and_then(|c| f.strip_prefix(c).ok()) {
        Some(rel) => rel.display().to_string(),
        None => f.display().to_string(),
    };
    files.iter().map(|f| show(f)).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use crate::scenario::{Overrides, Scenario};

    const C: &str = r#"level = "kilobots"
[model]
lambda = 0.6
dance = "fixed"
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[decision]
controller = "c"
program = "bee.c"
defines = { LAMBDA = 60, PI_1 = 30, PI_2 = 30 }
"#;

    fn read(text: &str) -> Scenario {
        Scenario::from_toml(text, "/nowhere/s.toml", &Overrides::default()).unwrap()
    }

    #[test]
    fn the_bee_reads_the_model_and_a_c_program_its_defines() {
        let c = read(C);
        let e = c.reads("model.lambda").unwrap_err();
        let expect = "no robot reads it (robots run the C program /nowhere/bee.c, which takes its defines): sweep decision.defines.LAMBDA, or tie the define to it: LAMBDA = \"model.lambda * 100\"";
        assert_eq!(e, expect);
        let e = c.reads("model.sites.1.discovery").unwrap_err();
        assert!(
            e.contains(
                "sweep decision.defines.PI_2, or tie the define to it: PI_2 = \"model.sites.1.discovery * 100\""
            ),
            "{e}"
        );
        assert!(c.reads("model.sites.0.quality").is_err());
        assert!(c.reads("walk.straight_mean").unwrap_err().contains("decision.defines.NAME"));
        assert!(c.reads("decision.max_distance").is_err());
        for read in ["decision.defines.LAMBDA", "time.steps", "ir.range", "robot.speed", "seed"] {
            assert_eq!(c.reads(read), Ok(()), "{read}");
        }
        // A tie reads its key and the keys above it.
        let tied = c.edit([("decision.defines.LAMBDA", "model.lambda * 100".into())]).unwrap();
        assert_eq!(tied.reads("model.lambda"), Ok(()));
        assert_eq!(tied.reads("model"), Ok(()));
        assert!(tied.reads("model.sites.0.discovery").is_err());
        // The Rust bee reads everything; the walk reads the walk only.
        let bee = c.edit([("decision.controller", "bee".into()), ("decision.program", toml::Value::Array(vec![]))]);
        let bee = bee.unwrap();
        for read in ["model.lambda", "model.sites.0.quality", "walk.straight_mean", "decision.max_distance"] {
            assert_eq!(bee.reads(read), Ok(()), "{read}");
        }
        assert!(bee.reads("decision.defines.LAMBDA").unwrap_err().contains("only (controller = \"c\")"));
        let walk = bee.edit([("decision.controller", "walk".into())]).unwrap();
        assert_eq!(walk.reads("walk.long_turn"), Ok(()));
        assert_eq!(
            walk.reads("model.lambda").unwrap_err(),
            "no robot reads it (robots run the Rust walk (controller = \"walk\"))"
        );
        // Below the kilobots level every key is read.
        assert_eq!(Scenario::example().reads("walk.straight_mean"), Ok(()));
    }

    #[test]
    fn a_channel_models_keys_are_read_under_that_model_only() {
        let ideal = read(C);
        assert_eq!(
            ideal.reads("ir.reach").unwrap_err(),
            "only the robot channel model reads it, and this scenario runs the ideal one (set ir.model = \"robot\")"
        );
        assert!(ideal.reads("robot.serial_baud").is_err());
        assert_eq!(ideal.reads("ir.success"), Ok(()));
        let robot = ideal.edit([("ir.model", "robot".into())]).unwrap();
        assert_eq!(robot.reads("ir.reach"), Ok(()));
        assert_eq!(robot.reads("ir.period"), Ok(()));
        assert!(robot.reads("ir.distance_noise").unwrap_err().contains("only the ideal channel model"));
    }

    #[test]
    fn a_group_keeps_its_own_loop_under_the_robot_model_only() {
        let groups = r#"level = "kilobots"
[decision]
controller = "walk"
[[group]]
count = 3
loop_s = 0.0188
[[group]]
count = 2
"#;
        let e = Scenario::from_toml(groups, "/nowhere/s.toml", &Overrides::default()).unwrap_err().to_string();
        assert!(e.contains("group.0.loop_s") && e.contains("ir.model = \"robot\""), "{e}");
        let robot = format!("{groups}[ir]\nmodel = \"robot\"\n");
        let s = read(&robot);
        assert_eq!(s.groups()[0].loop_s, 0.0188);
        assert_eq!(s.groups()[1].loop_s, 0.0103);
        assert_eq!(read(&s.to_toml()).groups()[0].loop_s, 0.0188);
    }
}
