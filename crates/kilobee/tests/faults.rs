//! A robot program's faults are reported, never inherited: every C
//! replicate runs in a program host, so a crash, `exit()`, `abort()` or an
//! endless loop in the program ends the run with one line naming the robot,
//! the callback and the loop, exit status 3, and nothing written.

// This file uses some of the shared helpers.
#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{kilobee, s, scratch, stderr};

/// The fault programs (`tests/programs/faults/`).
fn program(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs/faults").join(name).canonicalize().unwrap()
}

/// Eight robots running `name` for `steps` windows of 20 loops, with a
/// trajectory every 10 loops.
fn scenario(dir: &Path, name: &str, replicates: u64, steps: u64, extra: &str) -> PathBuf {
    let text = format!(
        r#"level = "kilobots"
seed = 5
replicates = {replicates}
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]
[swarm]
n = 8
[time]
steps = {steps}
transient = 0
[decision]
window = 20
controller = "c"
program = "{}"
{extra}
[record]
trajectory_every = 10
contacts_delta_t = [0, 20]
"#,
        program(name).display()
    );
    let path = dir.join(format!("{}.toml", name.trim_end_matches(".c")));
    std::fs::write(&path, text).unwrap();
    path
}

/// The names in `dir`, sorted (none when it does not exist).
fn names(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut v: Vec<String> = entries.map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    v.sort();
    v
}

/// Every file of `dir` with its bytes.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    names(dir).into_iter().map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap())).collect()
}

/// Standard error without the load step's `note:` blocks (build notes:
/// compiler warnings, the ATmega328P sizes), which depend on the tools
/// installed.
pub fn errors(o: &Output) -> String {
    let text = stderr(o);
    let mut out = String::new();
    let mut in_note = false;
    for line in text.lines() {
        if line.starts_with("note: ") {
            in_note = true;
        } else if line.starts_with("error: ") || line.starts_with("warning: ") {
            in_note = false;
        }
        if !in_note {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

fn run_with_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kilobee"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("kilobee runs")
}

#[test]
fn each_fault_is_one_line_with_status_3_and_writes_nothing() {
    let dir = scratch("faults");
    let cases: [(&str, &str, &str); 8] = [
        ("null_write.c", "", "crashed in loop() at loop 17: SIGSEGV (invalid memory access)"),
        ("overrun.c", "", "crashed in loop() at loop 17: SIGSEGV (invalid memory access)"),
        (
            "divide.c",
            "",
            "crashed in loop() at loop 17: SIGFPE (arithmetic error: integer division by zero or overflow)",
        ),
        ("abort.c", "", "crashed in loop() at loop 17: abort()"),
        ("exit.c", "defines = { STATUS = 0 }", "exited in loop() at loop 17: exit(0)"),
        ("exit.c", "defines = { STATUS = 3 }", "exited in loop() at loop 17: exit(3)"),
        ("endless_loop.c", "", "hung in loop() at loop 17: no return within 0.3 s (the call time limit)"),
        ("endless_setup.c", "", "hung in setup() at loop 0: no return within 0.3 s (the call time limit)"),
    ];
    for (name, extra, expect) in cases {
        let file = scenario(&dir, name, 3, 2, extra);
        let out = dir.join("fresh");
        let o = kilobee(&["run", s(&file), "--out", s(&out), "-q", "--call-timeout", "0.3", "--threads", "2"]);
        assert_eq!(o.status.code(), Some(3), "{name}: {}", stderr(&o));
        // The lowest replicate that faulted, whatever the threads.
        assert_eq!(errors(&o), format!("error: replicate 0: robot 4's program {expect}\n"), "{name}");
        assert!(!out.exists(), "{name}: {:?}", names(&out));
        assert!(o.stdout.is_empty(), "{name}: no summary line");
    }
    // Into a directory holding an earlier run: untouched, no temporary file.
    let healthy = scenario(&dir, "healthy.c", 2, 2, "");
    let out = dir.join("earlier");
    let o = kilobee(&["run", s(&healthy), "--out", s(&out), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = contents(&out);
    assert_eq!(
        names(&out),
        [
            "botinfo.csv",
            "contacts.csv",
            "detections.csv",
            "scenario.toml",
            "serial.csv",
            "summary.json",
            "timeseries.csv",
            "trajectory.csv"
        ]
    );
    for name in ["null_write.c", "endless_loop.c"] {
        let file = scenario(&dir, name, 3, 2, "");
        let o = kilobee(&["run", s(&file), "--out", s(&out), "-q", "--call-timeout", "0.3"]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(contents(&out) == before, "{name}: the earlier run's files changed: {:?}", names(&out));
    }
}

#[test]
fn a_long_replicate_that_crashes_leaves_no_spool_files() {
    // Spools spill to `.NAME.R.tmp` files in --out beyond 256 KiB: a long
    // trajectory does, and the crash at its end must remove them.
    let dir = scratch("spools");
    let file = scenario(&dir, "null_write.c", 1, 2, "defines = { FAULT_LOOP = 30000 }");
    let text = std::fs::read_to_string(&file).unwrap().replace("steps = 2\n", "steps = 2000\n");
    std::fs::write(&file, text.replace("trajectory_every = 10", "trajectory_every = 1")).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let o = kilobee(&["run", s(&file), "--out", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("robot 4's program crashed in loop() at loop 30000"), "{}", stderr(&o));
    assert_eq!(names(&out), Vec::<String>::new());
}

#[test]
fn a_healthy_program_gives_the_same_bytes_in_process_and_in_hosts_at_any_thread_count() {
    let dir = scratch("identical");
    let file = scenario(&dir, "healthy.c", 5, 12, "");
    let mut runs = Vec::new();
    for (threads, host) in [("1", "on"), ("3", "on"), ("2", "off")] {
        let out = dir.join(format!("out-{threads}-{host}"));
        let o = run_with_env(
            &["run", s(&file), "--out", s(&out), "-q", "--threads", threads],
            &[("KILOBEE_PROGRAM_HOST", host)],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        runs.push(contents(&out));
    }
    assert!(runs[0] == runs[1], "threads 1 and 3 differ");
    assert!(runs[0] == runs[2], "program host and in-process differ");
    let trajectory = &runs[0].iter().find(|f| f.0 == "trajectory.csv").unwrap().1;
    assert_eq!(trajectory.iter().filter(|&&b| b == b'\n').count(), 1 + 5 * (12 * 20 / 10 + 1) * 8);
    // Percolation of the contact networks: the same through hosts and in-process.
    let mut tables = Vec::new();
    for host in ["on", "off"] {
        let out = dir.join(format!("perc-{host}"));
        let args = ["percolation", "--source", "kilobots", s(&file), "--delta-t", "0,20", "--bootstrap", "5"];
        let o = run_with_env(&[&args[..], &["--out", s(&out)]].concat(), &[("KILOBEE_PROGRAM_HOST", host)]);
        assert!(o.status.success(), "{}", stderr(&o));
        tables.push(contents(&out));
    }
    assert!(tables[0] == tables[1], "percolation differs between host and in-process");
}

#[test]
fn sweeps_and_percolation_report_faults_with_status_3() {
    let dir = scratch("sweep-faults");
    let file = scenario(&dir, "divide.c", 2, 2, "");
    let text = std::fs::read_to_string(&file).unwrap() + "[sweep]\n\"ir.range\" = [8.0, 10.0]\n";
    std::fs::write(&file, text).unwrap();
    let out = dir.join("sweep");
    let o = kilobee(&["sweep", s(&file), "--out", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("robot 4's program crashed in loop() at loop 17: SIGFPE"), "{}", stderr(&o));
    assert!(!out.join("results.csv").exists());
    let file = scenario(&dir, "abort.c", 2, 2, "");
    let out = dir.join("perc");
    let o = kilobee(&["percolation", "--source", "kilobots", s(&file), "--delta-t", "0,20", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).ends_with("robot 4's program crashed in loop() at loop 17: abort()\n"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn the_call_time_limit_is_checked() {
    let dir = scratch("limits");
    let file = scenario(&dir, "healthy.c", 1, 1, "");
    let out = dir.join("out");
    let o = kilobee(&["run", s(&file), "--out", s(&out), "--call-timeout", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o), "error: --call-timeout = 0: allowed seconds in [0.01, 86400]\n");
    let o = run_with_env(&["run", s(&file), "--out", s(&out), "-q"], &[("KILOBEE_CALL_TIMEOUT", "soon")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("KILOBEE_CALL_TIMEOUT = soon: allowed seconds in [0.01, 86400]"), "{}", stderr(&o));
    assert!(!out.exists());
    // From the environment, as from the flag.
    let file = scenario(&dir, "endless_loop.c", 1, 2, "");
    let o = run_with_env(&["run", s(&file), "--out", s(&out), "-q"], &[("KILOBEE_CALL_TIMEOUT", "0.2")]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no return within 0.2 s"), "{}", stderr(&o));
}

/// The LED names of `trajectory.csv`'s rows at loop `at`.
fn leds_at(dir: &Path, at: &str) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let (lp, led) =
        (header.iter().position(|&c| c == "loop").unwrap(), header.iter().position(|&c| c == "led").unwrap());
    text.lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[lp] == at)
        .map(|c| c[led].to_string())
        .collect()
}

#[test]
fn a_misspelt_function_or_a_missing_main_exits_2_naming_it_and_writes_nothing() {
    let dir = scratch("load-errors");
    for (name, expect) in [("misspelt.c", "set_colour"), ("no_main.c", "main")] {
        let file = scenario(&dir, name, 2, 2, "");
        let out = dir.join("out");
        let o = kilobee(&["run", s(&file), "--out", s(&out), "-q"]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        let e = errors(&o);
        assert_eq!(e.lines().count(), 1, "{name}: one line: {e}");
        assert!(e.starts_with("error: ") && e.contains(expect), "{name}: {e}");
        assert!(!out.exists(), "{name}: {:?}", names(&out));
    }
    let e = errors(&kilobee(&["run", s(&scenario(&dir, "misspelt.c", 2, 2, "")), "--out", s(&dir.join("o")), "-q"]));
    assert!(e.contains("docs/emulator.md"), "says where the API is listed: {e}");
}

#[test]
fn kilolib_calls_in_main_work_as_on_the_robot() {
    let dir = scratch("main-calls");
    let out = dir.join("out");
    let o = kilobee(&["run", s(&scenario(&dir, "main_calls.c", 1, 1, "")), "--out", s(&out), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Each robot's LED as its own main set it, from its own random byte.
    let leds = leds_at(&out, "0");
    assert_eq!(leds.len(), 8);
    assert!(leds.iter().all(|l| l == "red" || l == "blue"), "{leds:?}");
    assert!(leds.iter().any(|l| l == "red") && leds.iter().any(|l| l == "blue"), "per-robot random bytes: {leds:?}");
}

#[test]
fn editing_a_header_outside_the_programs_folder_rebuilds_it() {
    let dir = scratch("outside-header");
    std::fs::create_dir_all(dir.join("common")).unwrap();
    std::fs::create_dir_all(dir.join("prog")).unwrap();
    let header = dir.join("common/params.h");
    std::fs::write(&header, "#define COLOUR RGB(1, 0, 0)\n").unwrap();
    let program = dir.join("prog/colour.c");
    std::fs::write(
        &program,
        "#include <kilolib.h>\n#include \"../common/params.h\"\nstatic void setup(void) { set_color(COLOUR); }\n\
         static void loop(void) {}\nint main(void) { kilo_init(); kilo_start(setup, loop); return 0; }\n",
    )
    .unwrap();
    let file = dir.join("colour.toml");
    let text = std::fs::read_to_string(scenario(&dir, "healthy.c", 1, 1, "")).unwrap();
    let text = text.replace(&program_path("healthy.c"), &program.display().to_string());
    std::fs::write(&file, text).unwrap();
    let first = dir.join("first");
    assert!(kilobee(&["run", s(&file), "--out", s(&first), "-q"]).status.success());
    assert!(leds_at(&first, "0").iter().all(|l| l == "red"));
    std::fs::write(&header, "#define COLOUR RGB(0, 0, 1)\n").unwrap();
    let second = dir.join("second");
    let o = kilobee(&["run", s(&file), "--out", s(&second), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(leds_at(&second, "0").iter().all(|l| l == "blue"), "{:?}", leds_at(&second, "0"));
}

fn program_path(name: &str) -> String {
    program(name).display().to_string()
}
