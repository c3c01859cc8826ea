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
    assert ts["step"].tolist() == [int(x["step"]) for x in rows]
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
    assert ts["step"].dtype == np.int64 and (ts["step"] - 100).min() < 0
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
    assert list(r.serial.columns) == ["replicate", "loop", "robot", "line"]
    assert r.serial["line"].tolist() == [x["line"] for x in serial]
    assert list(r.botinfo.columns) == ["replicate", "loop", "robot", "text"]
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
        assert got["left_out"] == 1
        assert got["stationary"] == want["stationary"]
        assert got["consensus"] == want["consensus"]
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
