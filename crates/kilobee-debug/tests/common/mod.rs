//! What the tests share: a small swarm of one of the shipped robot programs.

use std::path::Path;

use kilobee_run::{Overrides, Scenario};

/// 30 still robots of `program` (robots/), no decision model (the camera
/// counts colours), poses and botinfo every 50 loops.
pub fn scenario(program: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(program);
    let text = format!(
        r#"
level = "kilobots"
seed = 5
[swarm]
n = 30
[time]
steps = 4
transient = 1
[arena]
radius = 14.0
[decision]
window = 400
controller = "c"
program = "{}"
[record]
trajectory_every = 50
"#,
        p.canonicalize().unwrap().display()
    );
    kilobee_run::program::load(Scenario::from_toml(&text, "programs.toml", &Overrides::default()).unwrap()).unwrap()
}
