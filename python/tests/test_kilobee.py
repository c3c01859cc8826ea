"""The Python package against the command line: same scenarios, same seeds,
identical numbers; every function, errors included.

The command line binary is $KILOBEE_BIN (the test command sets it to
target/release/kilobee).
"""

import csv
import io
import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kilobee
from kilobee import mean_field

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
BIN = os.environ.get("KILOBEE_BIN", str(ROOT / "target" / "release" / "kilobee"))


def cli(*args):
    p = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    return p


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


SMALL = """
level = "well-mixed"
seed = 3
replicates = 6
[model]
lambda = 0.6
sites = [{ quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 }]
[swarm]
initial = [5, 15, 15]
[time]
steps = 60
transient = 10
"""


# ---- scenarios and errors ----

def test_scenario_constructors_agree():
    a = kilobee.Scenario.from_toml(SMALL)
    d = {
        "level": "well-mixed", "seed": 3, "replicates": 6,
        "model": {"lambda": 0.6, "sites": [{"quality": 7, "discovery": 0.3}, {"quality": 10, "discovery": 0.3}]},
        "swarm": {"initial": [5, 15, 15]},
        "time": {"steps": 60, "transient": 10},
    }
    b = kilobee.Scenario.from_dict(d)
    assert a.to_toml() == b.to_toml()
    f = kilobee.Scenario.from_file(SCENARIOS / "symmetric.toml")
    assert "well-mixed" in f.to_toml()
    c = a.with_(**{"model.lambda": 0.3, "model.sites.1.quality": 12})
    assert "lambda = 0.3" in c.to_toml() and "quality = 12.0" in c.to_toml()
    assert "lambda = 0.6" in a.to_toml(), "with_ returns a copy"


def test_scenario_errors_carry_the_command_lines_message(tmp_path):
    bad = SMALL.replace("transient = 10", "transient = 100")
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    p = cli("run", path, "--out", tmp_path / "out")
    assert p.returncode == 2
    message = p.stderr.strip().removeprefix("error: ")
    with pytest.raises(kilobee.ScenarioError) as e:
        kilobee.Scenario.from_file(path)
    assert str(e.value) == message
    assert isinstance(e.value, ValueError)
    with pytest.raises(kilobee.ScenarioError, match="model.sites.0.quality"):
        kilobee.Scenario.from_toml(SMALL).with_(**{"model.sites.0.quality": 0.5})
    with pytest.raises(kilobee.ScenarioError, match="cannot read scenario"):
        kilobee.Scenario.from_file(tmp_path / "missing.toml")
    with pytest.raises(kilobee.ScenarioError):
        kilobee.Scenario.from_toml(SMALL).with_(**{"model.nope.x": 1})
    assert kilobee.ScenarioError.__module__ == "kilobee" and kilobee.ScenarioError.__name__ == "ScenarioError"


# ---- runs: identical to the command line ----

@pytest.mark.parametrize("level", ["mean-field", "well-mixed", "quenched"])
def test_run_equals_the_command_line(tmp_path, level):
    text = SMALL.replace('level = "well-mixed"', f'level = "{level}"')
    path = tmp_path / "s.toml"
    path.write_text(text)
    p = cli("run", path, "--out", tmp_path / "out", "--seed", 11, "--replicates", 4, "-q")
    assert p.returncode == 0, p.stderr
    r = kilobee.run(kilobee.Scenario.from_file(path), replicates=4, seed=11)
    rows = read_csv(tmp_path / "out" / "timeseries.csv")
    ts = r.timeseries
    assert len(ts) == len(rows)
    for j in range(3):
        # The CSV holds the shortest round-trip decimal of each float: parsing it back is exact.
        assert np.array_equal(ts[f"f_{j}"].to_numpy(), np.array([float(x[f"f_{j}"]) for x in rows]))
    # One name per unit: the CSV's `step` is the frame's `window`.
    assert "step" not in ts.columns
    assert ts["window"].tolist() == [int(x["step"]) for x in rows]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert r.summary == summary


def test_kilobots_detections_and_trajectory_equal_the_command_line(tmp_path):
    text = (SCENARIOS / "kilobots.toml").read_text()
    text = text.replace("replicates = 50", "replicates = 2").replace("steps = 200", "steps = 6")
    text = text.replace("transient = 50", "transient = 1").replace("trajectory_every = 0", "trajectory_every = 400")
    path = tmp_path / "k.toml"
    path.write_text(text)
    p = cli("run", path, "--out", tmp_path / "out", "-q")
    assert p.returncode == 0, p.stderr
    r = kilobee.run(kilobee.Scenario.from_file(path), threads=1)
    det = read_csv(tmp_path / "out" / "detections.csv")
    d = r.detections
    assert len(d) == len(det) > 0
    assert d["detected"].tolist() == [int(x["detected"]) for x in det]
    assert d["site_2"].tolist() == [int(x["site_2"]) for x in det]
    traj = read_csv(tmp_path / "out" / "trajectory.csv")
    t = r.trajectory
    assert len(t) == len(traj) == 2 * 35 * 13
    assert np.array_equal(t["x"].to_numpy(), np.array([float(x["x"]) for x in traj]))
    assert t["led"].tolist() == [x["led"] for x in traj]
    assert t["led"].dtype == "category" and list(t["led"].cat.categories)[:3] == ["off", "red", "green"]
    assert t["robot"].dtype == d["robot"].dtype == np.int64, "one dtype for robot in every frame"
    assert r.summary == json.loads((tmp_path / "out" / "summary.json").read_text())


def test_threads_do_not_change_results():
    s = kilobee.Scenario.from_toml(SMALL)
    a = kilobee.run(s, threads=1).timeseries
    b = kilobee.run(s, threads=2).timeseries
    assert a.equals(b)


def test_frames_numpy_and_polars():
    s = kilobee.Scenario.from_toml(SMALL)
    raw = kilobee.run(s, frame="numpy").timeseries
    assert isinstance(raw["f_0"], np.ndarray) and raw["f_0"].dtype == np.float64
    # The fractions come out of Rust as one array; columns are views of it.
    assert raw["f_0"].base is not None
    try:
        import polars  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError):
            kilobee.run(s, frame="polars").timeseries
    else:
        assert kilobee.run(s, frame="polars").timeseries.shape == (6 * 61, 5)
    with pytest.raises(ValueError, match="frame"):
        kilobee.run(s, frame="excel").timeseries


def test_frames_have_signed_integers_one_dtype_and_categorical_leds():
    s = kilobee.Scenario.from_toml(SMALL)
    r = kilobee.run(s, replicates=1)
    ts = r.timeseries
    assert ts["window"].dtype == np.int64 and (ts["window"] - 100).min() < 0
    raw = kilobee.run(s, replicates=1, frame="numpy").timeseries
    assert all(v.dtype.kind != "u" for v in raw.values())


def test_run_errors():
    s = kilobee.Scenario.from_toml(SMALL)
    with pytest.raises(ValueError, match="frame = 'xlsx'"):
        kilobee.run(s, frame="xlsx")
    with pytest.raises(ValueError, match="threads = 0"):
        kilobee.run(s, threads=0)
    with pytest.raises(TypeError):
        kilobee.run(42)


# ---- C programs: faults are reported, never inherited ----

FAULTS = ROOT / "crates" / "kilobee" / "tests" / "programs" / "faults"


def c_scenario(program, replicates=2, steps=2, extra="", every=10):
    """Eight robots running `program` (a file of FAULTS) for `steps` windows of 20 loops, poses every `every`."""
    return kilobee.Scenario.from_toml(
        f"""
level = "kilobots"
seed = 5
replicates = {replicates}
[model]
lambda = 0.6
dance = "fixed"
sites = [{{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }}]
[swarm]
n = 8
[time]
steps = {steps}
transient = 0
[decision]
window = 20
controller = "c"
program = "{FAULTS / program}"
{extra}
[record]
trajectory_every = {every}
""",
        "faults.toml",
    )


def test_a_crashing_program_raises_program_error_and_the_interpreter_lives_on():
    assert issubclass(kilobee.ProgramError, RuntimeError)
    with pytest.raises(kilobee.ProgramError) as e:
        kilobee.run(c_scenario("null_write.c"), threads=2)
    assert str(e.value) == "replicate 0: robot 4's program crashed in loop() at loop 17: SIGSEGV (invalid memory access)"
    with pytest.raises(kilobee.ProgramError, match=r"robot 4's program exited in loop\(\) at loop 17: exit\(3\)$"):
        kilobee.run(c_scenario("exit.c", extra="defines = { STATUS = 3 }"))
    with pytest.raises(kilobee.ProgramError, match=r"in loop\(\) at loop 17: abort\(\)$"):
        kilobee.run(c_scenario("abort.c"))
    # Still here: a healthy program runs afterwards, in the same interpreter.
    r = kilobee.run(c_scenario("healthy.c"))
    assert len(r.timeseries) == 2 * 3


def test_a_misspelt_function_raises_scenario_error_naming_it_and_the_interpreter_lives_on():
    with pytest.raises(kilobee.ScenarioError, match="set_colour; docs/emulator.md"):
        kilobee.run(c_scenario("misspelt.c"))
    with pytest.raises(kilobee.ScenarioError, match=r"has no main\(\)"):
        kilobee.run(c_scenario("no_main.c"))
    assert len(kilobee.run(c_scenario("main_calls.c")).timeseries) == 2 * 3


def test_a_hung_program_raises_after_the_call_time_limit(monkeypatch):
    import time

    monkeypatch.setenv("KILOBEE_CALL_TIMEOUT", "0.3")
    t = time.monotonic()
    with pytest.raises(kilobee.ProgramError, match=r"robot 4's program hung in setup\(\) at loop 0: no return within 0.3 s"):
        kilobee.run(c_scenario("endless_setup.c"), threads=1)
    assert time.monotonic() - t < 10
    monkeypatch.setenv("KILOBEE_CALL_TIMEOUT", "forever")
    with pytest.raises(kilobee.ScenarioError, match="KILOBEE_CALL_TIMEOUT = forever: allowed seconds"):
        kilobee.run(c_scenario("healthy.c"))


def test_a_c_program_from_python_equals_the_command_line(tmp_path):
    s = c_scenario("healthy.c", replicates=3, steps=6)
    path = tmp_path / "c.toml"
    path.write_text(s.text)
    p = cli("run", path, "--out", tmp_path / "out", "-q")
    assert p.returncode == 0, p.stderr
    r = kilobee.run(kilobee.Scenario.from_file(path), threads=2)
    traj = read_csv(tmp_path / "out" / "trajectory.csv")
    assert np.array_equal(r.trajectory["x"].to_numpy(), np.array([float(x["x"]) for x in traj]))
    assert r.summary == json.loads((tmp_path / "out" / "summary.json").read_text())
    serial = read_csv(tmp_path / "out" / "serial.csv")
    assert list(r.serial.columns) == ["replicate", "loop", "window", "robot", "line"]
    assert r.serial["line"].tolist() == [x["line"] for x in serial]
    assert list(r.botinfo.columns) == ["replicate", "loop", "window", "robot", "text"]
    # Rust controllers print nothing: no serial table.
    assert kilobee.run(kilobee.Scenario.from_toml(SMALL)).serial is None


COLOURS_C = ROOT / "crates" / "kilobee-run" / "tests" / "programs" / "colours.c"


def test_a_run_without_a_model_counts_colours_as_the_command_line(tmp_path):
    # colours.c: robot uid shows (uid % 3 + w) % 4 of red, green, yellow, off in window w.
    text = f"""
level = "kilobots"
seed = 3
replicates = 2
[swarm]
n = 7
[time]
steps = 4
transient = 2
[decision]
window = 10
controller = "c"
program = "{COLOURS_C}"
defines = {{ WINDOW = "decision.window" }}
"""
    path = tmp_path / "camera.toml"
    path.write_text(text)
    p = cli("run", path, "--out", tmp_path / "out", "-q")
    assert p.returncode == 0, p.stderr
    r = kilobee.run(kilobee.Scenario.from_file(path))
    names = ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"]
    assert r.k is None and r.colours == names
    ts = r.timeseries
    assert list(ts.columns) == ["replicate", "window", *names]
    assert ts[ts.replicate == 0][["off", "red", "green", "yellow"]].values.tolist() == [
        [0, 3, 2, 2], [2, 0, 3, 2], [2, 2, 0, 3], [3, 2, 2, 0], [0, 3, 2, 2]]
    assert ts["red"].dtype == np.int64, "whole counts, signed"
    rows = read_csv(tmp_path / "out" / "timeseries.csv")
    assert ts["yellow"].tolist() == [int(x["yellow"]) for x in rows]
    assert r.summary == json.loads((tmp_path / "out" / "summary.json").read_text())
    assert r.summary["model"] is None and "stationary" not in r.summary and "detected" not in r.summary
    colours = pd.DataFrame(r.summary["colours"])
    assert list(colours.columns) == names
    assert colours.loc["mean", "red"] == pytest.approx(7 / 3)
    assert list(r.detections.columns) == ["replicate", "window", "robot", "detected"]
    assert "camera run" in repr(r)


def test_ctrl_c_ends_a_program_host_in_the_middle_of_a_replicate():
    import signal
    import sys
    import time

    # One long replicate of a C program: Ctrl-C after a second kills its host.
    code = (
        "import kilobee, sys\n"
        f"s = kilobee.Scenario.from_toml({c_scenario('healthy.c', replicates=1, steps=2000000, every=0).text!r})\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    kilobee.run(s, threads=1)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    t = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 3 and "interrupted" in out
    assert time.monotonic() - t < 5


# ---- mean field ----

def test_mean_field_equals_the_command_line():
    p = cli("mean-field", "stationary", "--quality", "7,10", "--discovery", "0.3,0.3", "--lambda", "0.6", "--format", "json")
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    got = mean_field.stationary([7, 10], [0.3, 0.3], 0.6)
    assert got == {"f": want["f"], "consensus": want["consensus"], "stable": want["stable"], "eigenvalues": want["eigenvalues"]}
    # The closed form at lambda = 0 (f_j = pi_j q_j f_0, each site alone).
    s0 = mean_field.stationary([7, 10], [0.3, 0.3], 0.0)
    f0 = 1 / (1 + 0.3 * 7 + 0.3 * 10)
    assert math.isclose(s0["f"][0], f0, rel_tol=1e-9)
    p = cli("mean-field", "crossover", "--quality", "7,10", "--discovery", "0.3,0.3", "--format", "json")
    want = json.loads(p.stdout)
    got = mean_field.crossover([7, 10], [0.3, 0.3])
    assert got == {"lambda_star": want["lambda_star"], "regime": want["regime"]}


def test_integrate_equals_the_command_line():
    p = cli("mean-field", "integrate", "--quality", "7,10", "--discovery", "0.3,0.3", "--lambda", "0.6", "--t-end", "20")
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    got = mean_field.integrate([7, 10], [0.3, 0.3], 0.6, t_end=20)
    assert got.shape == (21, 3)
    want = np.array([[float(r[f"f_{j}"]) for j in range(3)] for r in rows])
    assert np.array_equal(got, want)
    # Conservation: the fractions sum to one.
    assert np.allclose(got.sum(axis=1), 1.0, atol=1e-12)


def test_mean_field_errors():
    with pytest.raises(ValueError, match="lambda"):
        mean_field.stationary([7, 10], [0.3, 0.3], 1.5)
    with pytest.raises(ValueError, match="one per site"):
        mean_field.crossover([7, 10], [0.3])
    with pytest.raises(ValueError, match="rtol"):
        mean_field.integrate([7, 10], [0.3, 0.3], 0.6, rtol=2)


# ---- percolation, sweep, analyse ----

def test_percolation_equals_the_command_line(tmp_path):
    p = cli("percolation", "--n", 35, "--configs", 80, "--bootstrap", 20, "--seed", 5, "--out", tmp_path / "p", "--format", "json")
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    threshold, table = kilobee.percolation(n=35, configs=80, bootstrap=20, seed=5)
    for key in ("r_star", "r_star_err", "eta_star", "radius", "n", "configs"):
        assert threshold[key] == want[key], key
    rows = read_csv(tmp_path / "p" / "percolation.csv")
    assert np.array_equal(table["mean_size"].to_numpy(), np.array([float(r["mean_size"]) for r in rows]))
    with pytest.raises(ValueError, match="r_min"):
        kilobee.percolation(r_min=5, r_max=4)


def test_sweep_equals_the_command_line(tmp_path):
    text = SMALL + '\n[sweep]\n"model.lambda" = [0.2, 0.8]\n'
    path = tmp_path / "s.toml"
    path.write_text(text)
    p = cli("sweep", path, "--out", tmp_path / "cli", "-q")
    assert p.returncode == 0, p.stderr
    got = kilobee.sweep(kilobee.Scenario.from_file(path), tmp_path / "py")
    assert got == {"points": 2, "replicates": 6, "done_before": 0, "ran": 12, "complete": True}
    for name in ("results.csv", "points.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    with pytest.raises(kilobee.ScenarioError, match="kilobee.sweep"):
        kilobee.run(kilobee.Scenario.from_file(path))
    # Resuming does nothing; another scenario in the same directory is refused.
    assert kilobee.sweep(kilobee.Scenario.from_file(path), tmp_path / "py")["ran"] == 0
    other = kilobee.Scenario.from_toml(text.replace("quality = 10", "quality = 12"), str(path))
    with pytest.raises(kilobee.ScenarioError, match="another scenario"):
        kilobee.sweep(other, tmp_path / "py")


def test_analyse_counts_equals_the_command_line(tmp_path):
    rows = ["window,frame,red,green,blue,white,total,accepted"]
    for w in range(60):
        red = 5 + w % 3
        ok = w != 17
        rows.append(f"{w},f{w}.jpg,{red},{15 - w % 3},{15 if ok else 14},0,{35 if ok else 34},{'true' if ok else 'false'}")
    text = "\n".join(rows) + "\n"
    path = tmp_path / "counts.csv"
    path.write_text(text)
    p = cli("analyse", path, "--n", 35, "--transient", 10)
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    for counts in (path, str(path), text, pd.read_csv(path)):
        got = kilobee.analyse(counts, n=35, transient=10)
        assert got.left_out == 1
        assert got.summary == want
        assert got.consensus == want["consensus"]
    with pytest.raises(ValueError, match="transient"):
        kilobee.analyse(path, n=35, transient=1000)


def test_help_shows_docstrings():
    assert "Runs a scenario" in kilobee.run.__doc__
    assert "stationary point" in mean_field.stationary.__doc__
    assert kilobee.__version__


def test_ctrl_c_stops_a_long_run():
    import signal
    import sys
    import time

    # 10^5 replicates of a well-mixed swarm: minutes; Ctrl-C after one second.
    code = (
        "import kilobee, sys\n"
        f"s = kilobee.Scenario.from_toml({SMALL!r}).with_(replicates=100000, **{{'time.steps': 2000}})\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    kilobee.run(s, threads=1)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    t = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 3 and "interrupted" in out
    # Within a few replicates of the signal (each takes milliseconds).
    assert time.monotonic() - t < 5


def test_readme_example_runs(tmp_path):
    import sys

    text = (ROOT / "README.md").read_text()
    section = text[text.index("## From Python"):]
    code = section[section.index("```python\n") + len("```python\n"):]
    code = code[:code.index("```")]
    (tmp_path / "scenarios").symlink_to(SCENARIOS)
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    # Five lambdas; with matplotlib a figure, without it the rows.
    assert (tmp_path / "lambda.png").exists() or p.stdout.count("(") == 5


# ---- time columns: one name per unit ----

def small_kilobots(tmp_path, contacts="[]", every=400):
    """kilobots.toml cut to 2 replicates of 6 windows of 800 loops, poses every `every` loops."""
    text = (SCENARIOS / "kilobots.toml").read_text()
    text = text.replace("replicates = 50", "replicates = 2").replace("steps = 200", "steps = 6")
    text = text.replace("transient = 50", "transient = 1").replace("trajectory_every = 0", f"trajectory_every = {every}")
    text = text.replace("contacts_delta_t = []", f"contacts_delta_t = {contacts}")
    path = tmp_path / "k.toml"
    path.write_text(text)
    return path


def test_time_is_window_in_every_time_series_and_loop_with_its_window_elsewhere(tmp_path):
    for level in ["mean-field", "well-mixed", "quenched"]:
        ts = kilobee.run(kilobee.Scenario.from_toml(SMALL.replace('"well-mixed"', f'"{level}"')), replicates=2).timeseries
        assert list(ts.columns[:2]) == ["replicate", "window"], level
        # The mean field is one trajectory, whatever replicates says.
        assert ts["window"].tolist() == list(range(61)) * (1 if level == "mean-field" else 2), level
    # Kilobots: each pose's loop and its window, loop // decision.window (800 loops).
    path = small_kilobots(tmp_path)
    assert cli("run", path, "--out", tmp_path / "out", "-q").returncode == 0
    t = kilobee.run(kilobee.Scenario.from_file(path)).trajectory
    assert list(t.columns) == ["replicate", "loop", "window", "robot", "x", "y", "heading", "led"]
    rows = read_csv(tmp_path / "out" / "trajectory.csv")
    assert t["loop"].tolist() == [int(x["loop"]) for x in rows]
    assert t["window"].tolist() == [int(x["loop"]) // 800 for x in rows]
    assert sorted(set(t["window"])) == list(range(7)) and t["window"].dtype == np.int64
    # Loops 0 and 400 lie in window 0, 800 in window 1.
    assert t[t.loop == 400]["window"].unique().tolist() == [0] and t[t.loop == 800]["window"].unique().tolist() == [1]
    # Quenched: no loops, the trajectory's time is the step, that is the window.
    text = SMALL.replace('"well-mixed"', '"quenched"') + "[record]\ntrajectory_every = 10\n"
    qpath = tmp_path / "q.toml"
    qpath.write_text(text)
    assert cli("run", qpath, "--out", tmp_path / "q", "-q").returncode == 0
    q = kilobee.run(kilobee.Scenario.from_file(qpath)).trajectory
    assert list(q.columns) == ["replicate", "window", "robot", "x", "y", "heading", "led"]
    assert q["window"].tolist() == [int(x["loop"]) for x in read_csv(tmp_path / "q" / "trajectory.csv")]


def test_serial_lines_and_botinfo_texts_have_their_window(tmp_path):
    # messages.c prints every loop; gradient.c has a botinfo text. 20 loops per window.
    for program, table in (("messages.c", "serial"), ("gradient.c", "botinfo")):
        path = tmp_path / f"{table}.toml"
        path.write_text(f"""
level = "kilobots"
seed = 3
replicates = 2
[swarm]
n = 6
[time]
steps = 3
transient = 0
[decision]
window = 20
controller = "c"
program = "{ROOT / 'robots' / program}"
[record]
trajectory_every = 10
""")
        assert cli("run", path, "--out", tmp_path / table, "-q").returncode == 0
        got = getattr(kilobee.run(kilobee.Scenario.from_file(path)), table)
        rows = read_csv(tmp_path / table / f"{table}.csv")
        assert list(got.columns[:4]) == ["replicate", "loop", "window", "robot"]
        assert got["loop"].tolist() == [int(x["loop"]) for x in rows]
        assert got["window"].tolist() == [int(x["loop"]) // 20 for x in rows]
        assert set(got["window"]) == {0, 1, 2, 3}, table


def test_contacts_equal_the_command_line(tmp_path):
    path = small_kilobots(tmp_path, contacts="[0, 400]", every=0)
    assert cli("run", path, "--out", tmp_path / "out", "-q").returncode == 0
    r = kilobee.run(kilobee.Scenario.from_file(path))
    c = r.contacts
    rows = read_csv(tmp_path / "out" / "contacts.csv")
    assert list(c.columns) == ["replicate", "window", "delta_t", "i", "j", "distance"] == list(rows[0])
    assert len(c) == len(rows) > 0
    for name in ["replicate", "window", "delta_t", "i", "j"]:
        assert c[name].tolist() == [int(x[name]) for x in rows], name
        assert c[name].dtype == np.int64
    assert np.array_equal(c["distance"].to_numpy(), np.array([float(x["distance"]) for x in rows]))
    assert set(c["delta_t"]) == {0, 400} and (c["i"] < c["j"]).all()
    assert r.trajectory is None
    assert kilobee.run(kilobee.Scenario.from_toml(SMALL)).contacts is None
    assert isinstance(kilobee.run(kilobee.Scenario.from_file(path), frame="numpy").contacts["i"], np.ndarray)


# ---- analyse returns frames ----

def test_analyse_returns_the_command_lines_tables_as_frames(tmp_path):
    p = cli("run", SCENARIOS / "symmetric.toml", "--out", tmp_path / "run", "--replicates", 5, "-q")
    assert p.returncode == 0, p.stderr
    p = cli("analyse", tmp_path / "run" / "timeseries.csv", "--n", 35, "--out", tmp_path / "a")
    assert p.returncode == 0, p.stderr
    want = json.loads((tmp_path / "a" / "analysis.json").read_text())
    hist = read_csv(tmp_path / "a" / "histograms.csv")
    r = kilobee.run(SCENARIOS / "symmetric.toml", replicates=5)
    # A Result's own time series (its `window` column) analyses as timeseries.csv.
    for source in (tmp_path / "run" / "timeseries.csv", r.timeseries):
        a = kilobee.analyse(source, n=35)
        assert a.summary == want
        assert list(a.histograms.columns) == ["f", "p_0", "p_1", "p_2"] == list(hist[0])
        for name in a.histograms.columns:
            assert np.array_equal(a.histograms[name].to_numpy(), np.array([float(x[name]) for x in hist])), name
        assert len(a.histograms) == 36, "N + 1 exact bins"
        assert a.stationary["state"].tolist() == [0, 1, 2]
        assert a.stationary["mean"].tolist() == want["stationary"]["mean"]
        assert a.stationary["sem"].tolist() == want["stationary"]["sem"]
        assert dict(zip(a.outcomes["outcome"], a.outcomes["frequency"])) == want["outcomes"]
        assert a.consensus == want["consensus"] and a.jsd_f1_f2 == want["jsd_f1_f2"]
        assert (a.replicates, a.samples, a.transient, a.left_out) == (5, want["samples"], 50, 0)
    # P(f_j) sums to one per state.
    assert np.allclose(a.histograms[["p_0", "p_1", "p_2"]].sum().to_numpy(), 1.0, atol=1e-12)
    with pytest.raises(ValueError, match="frame = 'xml'"):
        kilobee.analyse(tmp_path / "run" / "timeseries.csv", frame="xml")
    raw = kilobee.analyse(tmp_path / "run" / "timeseries.csv", n=35, frame="numpy")
    assert raw.stationary["state"].dtype == np.int64 and isinstance(raw.histograms["f"], np.ndarray)


# ---- run(..., out=DIR): the command's run directory ----

def assert_same_dirs(a, b):
    names = sorted(p.name for p in Path(a).iterdir())
    assert names == sorted(p.name for p in Path(b).iterdir())
    assert "scenario.toml" in names and "summary.json" in names
    for name in names:
        assert (Path(a) / name).read_bytes() == (Path(b) / name).read_bytes(), name
    return names


def test_run_out_writes_the_same_run_directory_as_the_command_line(tmp_path):
    # A file, edits and a dict; well mixed, kilobots with every table, a C program.
    path = tmp_path / "s.toml"
    path.write_text(SMALL)
    assert cli("run", path, "--out", tmp_path / "cli", "--seed", 11, "--set", "model.lambda=0.3", "-q").returncode == 0
    r = kilobee.run(kilobee.Scenario.from_file(path).with_(**{"model.lambda": 0.3}), seed=11, out=tmp_path / "py")
    assert assert_same_dirs(tmp_path / "cli", tmp_path / "py") == ["scenario.toml", "summary.json", "timeseries.csv"]
    assert "lambda = 0.3" in (tmp_path / "py" / "scenario.toml").read_text(), "the scenario that ran"
    assert r.summary == json.loads((tmp_path / "py" / "summary.json").read_text())
    d = {"level": "well-mixed", "seed": 4, "model": {"lambda": 0.5, "sites": [{"quality": 7, "discovery": 0.3}] * 2},
         "swarm": {"initial": [35, 0, 0]}, "time": {"steps": 40, "transient": 5}}
    dpath = tmp_path / "d.toml"
    dpath.write_text(kilobee.Scenario.from_dict(d).text)
    assert cli("run", dpath, "--out", tmp_path / "dcli", "-q").returncode == 0
    kilobee.run(d, out=tmp_path / "dpy")
    assert_same_dirs(tmp_path / "dcli", tmp_path / "dpy")
    kpath = small_kilobots(tmp_path, contacts="[0, 400]")
    assert cli("run", kpath, "--out", tmp_path / "kcli", "-q").returncode == 0
    kilobee.run(kpath, out=tmp_path / "kpy", threads=1)
    assert assert_same_dirs(tmp_path / "kcli", tmp_path / "kpy") == [
        "contacts.csv", "detections.csv", "scenario.toml", "summary.json", "timeseries.csv", "trajectory.csv"]
    cpath = tmp_path / "c.toml"
    cpath.write_text(c_scenario("healthy.c", replicates=2, steps=4).text)
    assert cli("run", cpath, "--out", tmp_path / "ccli", "-q").returncode == 0
    kilobee.run(cpath, out=tmp_path / "cpy")
    assert "serial.csv" in assert_same_dirs(tmp_path / "ccli", tmp_path / "cpy")


def test_run_out_refuses_as_the_command_line_and_leaves_nothing(tmp_path):
    (tmp_path / "sw").mkdir()
    (tmp_path / "sw" / "sweep.json").write_text("{}")
    path = tmp_path / "s.toml"
    path.write_text(SMALL)
    p = cli("run", path, "--out", tmp_path / "sw", "-q")
    assert p.returncode == 2
    with pytest.raises(kilobee.ScenarioError) as e:
        kilobee.run(kilobee.Scenario.from_file(path), out=tmp_path / "sw")
    assert str(e.value) == p.stderr.strip().removeprefix("error: ")
    assert sorted(x.name for x in (tmp_path / "sw").iterdir()) == ["sweep.json"]
    with pytest.raises(kilobee.ProgramError):
        kilobee.run(c_scenario("null_write.c"), out=tmp_path / "crash")
    assert not (tmp_path / "crash").exists()
    with pytest.raises(ValueError, match="frame"):
        kilobee.run(kilobee.Scenario.from_file(path), out=tmp_path / "f", frame="csv")
    assert not (tmp_path / "f").exists()


# ---- the wheel's `kilobee` command ----

def console(*args, cwd=ROOT):
    import sys

    exe = Path(sys.executable).parent / "kilobee"
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_the_console_command_is_the_command_line(tmp_path):
    import sys

    assert (Path(sys.executable).parent / "kilobee").exists(), "the wheel installs a kilobee command"
    want = subprocess.run([BIN, "--version"], capture_output=True, text=True)
    got = console("--version")
    assert (got.returncode, got.stdout) == (0, want.stdout) and want.stdout.startswith("kilobee ")
    for exe, out in ((BIN, "bin"), (None, "py")):
        args = ["run", "scenarios/symmetric.toml", "--out", tmp_path / out, "--replicates", 3, "-q"]
        p = console(*args) if exe is None else subprocess.run([exe, *map(str, args)], capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 0, p.stderr
    assert_same_dirs(tmp_path / "bin", tmp_path / "py")
    # Bad input: exit 2 and the same one line.
    bad = ["run", "scenarios/symmetric.toml", "--out", tmp_path / "bad", "--set", "model.lambda=1.5"]
    want = subprocess.run([BIN, *map(str, bad)], capture_output=True, text=True, cwd=ROOT)
    got = console(*bad)
    assert want.returncode == got.returncode == 2
    assert got.stderr == want.stderr and got.stderr.count("\n") == 1 and "model.lambda" in got.stderr
    assert not (tmp_path / "bad").exists()
    p = console("no-such-command")
    assert p.returncode == 2 and "no-such-command" in p.stderr


def test_the_console_command_runs_c_programs_in_its_program_hosts(tmp_path):
    # The study's bee.c on every robot, through the Python interpreter as program host.
    args = ["run", "scenarios/kilobots-c.toml", "--replicates", 2, "--set", "time.steps=3", "--set", "time.transient=0",
            "--set", "record.trajectory_every=400"]
    want = subprocess.run([BIN, *map(str, args), "--out", tmp_path / "bin", "-q"], capture_output=True, text=True, cwd=ROOT)
    assert want.returncode == 0, want.stderr
    got = console(*args, "--out", tmp_path / "py", "-q")
    assert got.returncode == 0, got.stderr
    assert "trajectory.csv" in assert_same_dirs(tmp_path / "bin", tmp_path / "py")
    # A crash is reported with exit 3, as by the binary.
    crash = tmp_path / "crash.toml"
    crash.write_text(c_scenario("null_write.c").text)
    want = subprocess.run([BIN, "run", crash, "--out", tmp_path / "c1", "-q"], capture_output=True, text=True)
    got = console("run", crash, "--out", tmp_path / "c2", "-q")
    assert want.returncode == got.returncode == 3
    assert got.stderr == want.stderr


# ---- docstrings: every public function and class documents its arguments ----

def public_api():
    import inspect

    items = []
    for name in kilobee.__all__:
        obj = getattr(kilobee, name)
        if inspect.isclass(obj) and not issubclass(obj, Exception):
            items.append((name, obj))
            for member, value in vars(obj).items():
                if not member.startswith("_"):
                    items.append((f"{name}.{member}", getattr(obj, member) if not isinstance(value, property) else value))
        elif inspect.isfunction(obj):
            items.append((name, obj))
    items += [(f"mean_field.{n}", getattr(mean_field, n)) for n in ("stationary", "crossover", "integrate")]
    from kilobee import _cli

    items.append(("console main", _cli.main))
    return items


def section(doc, title):
    """The lines of a numpy-style section (dedented), None when the docstring has none."""
    import textwrap

    lines = textwrap.dedent("\n".join(doc.splitlines()[1:])).splitlines()
    ruled = lambda j: j + 1 < len(lines) and lines[j] and lines[j + 1] and set(lines[j + 1]) == {"-"}  # noqa: E731
    for i in range(len(lines)):
        if lines[i] == title and ruled(i):
            body = []
            for j in range(i + 2, len(lines)):
                if ruled(j):
                    break
                body.append(lines[j])
            return [line for line in body if line.strip()]
    return None


NO_RAISES = {"Scenario.to_toml", "Result", "Analysis", "DebugSession", "ReplayPage"}


def test_every_public_function_and_class_documents_its_arguments_returns_and_raises():
    import inspect
    import pydoc

    checked = 0
    for name, obj in public_api():
        doc = obj.__doc__ or ""
        assert doc.strip(), f"{name}: no docstring"
        if isinstance(obj, property):
            assert section(doc, "Returns"), f"{name}: no Returns section"
            checked += 1
            continue
        target = obj.__init__ if inspect.isclass(obj) else obj
        params = [p for p in inspect.signature(target).parameters.values() if p.name not in ("self", "cls")]
        if params:
            entries = section(doc, "Parameters")
            assert entries is not None, f"{name}: no Parameters section"
            named = set()
            for line in entries:
                if line and not line.startswith(" "):
                    named.update(x.strip() for x in line.split(":")[0].split(","))
            for p in params:
                want = "**" + p.name if p.kind is p.VAR_KEYWORD else p.name
                assert want in named, f"{name}: parameter {want} not documented"
        if not inspect.isclass(obj):
            assert section(doc, "Returns"), f"{name}: no Returns section"
        if name not in NO_RAISES:
            assert section(doc, "Raises"), f"{name}: no Raises section"
        # help() shows it.
        assert doc.strip().splitlines()[0].strip() in pydoc.render_doc(obj), name
        checked += 1
    assert checked >= 20
    assert kilobee.ScenarioError.__doc__ and kilobee.ProgramError.__doc__
    # The checker can fail: a docstring without one of its parameters is caught.
    def f(a, b):
        """One line.

        Parameters
        ----------
        a : int
            A.

        Returns
        -------
        None
        """
    entries = section(f.__doc__, "Parameters")
    named = {line.split(":")[0].strip() for line in entries if line and not line.startswith(" ")}
    assert "a" in named and "b" not in named
