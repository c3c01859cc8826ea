"""kilobee from Python: honeybee-like collective decisions in Kilobot swarms.

The same scenario files, levels and numbers as the ``kilobee`` command, with
results as pandas (or polars) frames::

    import kilobee
    s = kilobee.Scenario.from_file("scenarios/symmetric.toml")
    r = kilobee.run(s.with_(**{"model.lambda": 0.3}), replicates=20, seed=1)
    r.timeseries          # DataFrame: replicate, step, f_0, f_1, f_2
    r.summary["stationary"]["mean"]

Functions: :func:`run`, :func:`sweep`, :func:`percolation`, :func:`analyse`,
and :mod:`kilobee.mean_field` (``stationary``, ``crossover``, ``integrate``).
Long calls release the GIL and stop at the next replicate on Ctrl-C.

Robots running a C program (``decision.controller = "c"``) run in child
processes of this interpreter (program hosts): a program that crashes,
calls ``exit()`` or hangs in one call for longer than the call time limit
(``KILOBEE_CALL_TIMEOUT`` seconds, default 10) raises :class:`ProgramError`
and the interpreter carries on.
"""

import json
import os
import sys

from . import _kilobee
from . import mean_field
from ._kilobee import ProgramError, ScenarioError

__all__ = [
    "Scenario", "ScenarioError", "ProgramError", "Result", "run", "sweep", "percolation", "analyse", "mean_field",
    "__version__",
]
__version__ = _kilobee.VERSION


def _register_program_host():
    # The host is this interpreter importing this very package (wherever
    # it was imported from), serving jobs on its standard streams.
    if not sys.executable:
        return  # embedded without an interpreter to start: C programs run in-process
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = (
        "import sys; sys.path.insert(0, " + repr(root) + "); "
        "from kilobee import _kilobee; sys.exit(_kilobee._serve_program_host())"
    )
    _kilobee._set_program_host(sys.executable, ["-c", code])


_register_program_host()


class Scenario:
    """A scenario file's text, checked as ``kilobee run`` checks it.

    Build one with :meth:`from_file`, :meth:`from_toml` or :meth:`from_dict`;
    :meth:`with_` returns a copy with keys changed by dotted paths, as sweep
    axes name them. A refused scenario raises :class:`ScenarioError` (a
    ``ValueError``) with the command line's one-line message.
    """

    def __init__(self, text, file="<scenario>"):
        self.text = text
        self.file = str(file)
        # Refused scenarios fail here, not at run time.
        self.resolved = _kilobee.resolve(self.text, self.file)

    @classmethod
    def from_file(cls, path):
        """Reads a scenario file; relative paths in it (positions, programs) are relative to it."""
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ScenarioError(f"cannot read scenario {path}: {e.strerror}") from None
        return cls(text, path)

    @classmethod
    def from_toml(cls, text, file="<string>"):
        """A scenario from TOML text."""
        return cls(text, file)

    @classmethod
    def from_dict(cls, d, file="<dict>"):
        """A scenario from a dict of sections, e.g. ``{"model": {"lambda": 0.6, "sites": [...]}, ...}``."""
        return cls(_kilobee.dict_to_toml(json.dumps(d)), file)

    def with_(self, **edits):
        """A copy with each ``"dotted.path": value`` set, e.g. ``s.with_(**{"model.lambda": 0.3})``."""
        pairs = [(path, json.dumps(value)) for path, value in edits.items()]
        return Scenario(_kilobee.edit(self.text, self.file, pairs), self.file)

    def to_toml(self):
        """The scenario with every default filled in (what ``kilobee run`` writes as scenario.toml)."""
        return self.resolved

    def __repr__(self):
        return f"Scenario({self.file!r})"


_FRAMES = ("pandas", "polars", "numpy")

# The LED colours in kilobee's order (kilobee-format): the categories of ``led``.
_LEDS = ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"]


def _check_frame(kind):
    if kind not in _FRAMES:
        raise ValueError(f"frame = {kind!r}: allowed 'pandas', 'polars' or 'numpy'")


def _frame(columns, kind):
    _check_frame(kind)
    import numpy as np

    # Signed 64-bit integers in every frame: ``ts.step - 100`` stays a
    # number, and a column has one dtype whichever frame holds it.
    columns = {
        name: col.astype(np.int64) if isinstance(col, np.ndarray) and col.dtype.kind == "u" else col
        for name, col in columns.items()
    }
    if kind == "numpy":
        return columns
    if kind == "polars":
        import polars as pl

        return pl.DataFrame(columns)
    import pandas as pd

    if "led" in columns:
        columns["led"] = pd.Categorical(columns["led"], categories=_LEDS)
    return pd.DataFrame(columns, copy=False)


class Result:
    """The result of :func:`run`.

    ``summary`` is a dict with the keys of summary.json. ``timeseries``,
    ``detections``, ``trajectory``, ``serial`` and ``botinfo`` are frames
    (pandas by default; polars with ``frame="polars"``; a dict of NumPy
    arrays with ``frame="numpy"``) with the columns of timeseries.csv,
    detections.csv, trajectory.csv, serial.csv and botinfo.csv.

    A run without a ``[model]`` (kilobots level) counts what a camera sees:
    ``k`` is None, ``colours`` names the LED colours, ``timeseries`` has the
    columns ``replicate, window, off, red, ...`` (robots per colour) and
    ``summary["colours"]`` the mean, std and sem of each colour's count
    (``pandas.DataFrame(r.summary["colours"])``).
    """

    def __init__(self, raw, frame):
        self._raw = raw
        self.frame = frame
        self.summary = json.loads(raw["summary"])
        self.level = raw["level"]
        self.k = raw["k"]
        self.colours = raw.get("colours")

    @property
    def timeseries(self):
        r = self._raw
        if self.colours is not None:
            cols = {"replicate": r["ts_replicate"], "window": r["ts_step"]}
            for j, name in enumerate(self.colours):
                cols[name] = r["ts_counts"][:, j]
            return _frame(cols, self.frame)
        cols = {"replicate": r["ts_replicate"], "step": r["ts_step"]}
        for j in range(self.k + 1):
            cols[f"f_{j}"] = r["ts_f"][:, j]
        return _frame(cols, self.frame)

    @property
    def detections(self):
        """Kilobots level: distinct robots each uncommitted robot heard per window (None at other levels)."""
        r = self._raw
        if "det_window" not in r:
            return None
        cols = {"replicate": r["det_replicate"], "window": r["det_window"], "robot": r["det_robot"], "detected": r["det_detected"]}
        for j in range(self.k or 0):
            cols[f"site_{j + 1}"] = r["det_sites"][:, j]
        return _frame(cols, self.frame)

    @property
    def trajectory(self):
        """Positions, headings and LEDs every ``record.trajectory_every`` loops (None when not recorded)."""
        r = self._raw
        if "tr_loop" not in r:
            return None
        cols = {
            "replicate": r["tr_replicate"],
            "loop": r["tr_loop"],
            "robot": r["tr_robot"],
            "x": r["tr_x"],
            "y": r["tr_y"],
            "heading": r["tr_heading"],
            "led": r["tr_led"],
        }
        return _frame(cols, self.frame)

    def _text(self, prefix, name):
        r = self._raw
        if prefix + "_loop" not in r:
            return None
        cols = {
            "replicate": r[prefix + "_replicate"],
            "loop": r[prefix + "_loop"],
            "robot": r[prefix + "_robot"],
            name: r[prefix + "_text"],
        }
        return _frame(cols, self.frame)

    @property
    def serial(self):
        """C programs: every line a robot printed (kilolib's debug.h), by replicate, loop and robot (None otherwise)."""
        return self._text("serial", "line")

    @property
    def botinfo(self):
        """C programs with a trajectory: each robot's botinfo text at each frame (None otherwise)."""
        return self._text("botinfo", "text")

    def __repr__(self):
        s = self.summary
        if self.colours is not None:
            means = {name: round(c["mean"], 4) for name, c in s["colours"].items()}
            return f"<kilobee.Result {s['level']} camera run: {s['replicates']} replicate(s), mean robots per colour {means}>"
        return f"<kilobee.Result {s['level']}: {s['replicates']} replicate(s), stationary f = {s['stationary']['mean']}>"


def _scenario(s):
    if isinstance(s, Scenario):
        return s
    if isinstance(s, (str, os.PathLike)) and os.path.exists(s):
        return Scenario.from_file(s)
    if isinstance(s, dict):
        return Scenario.from_dict(s)
    raise TypeError("scenario: allowed a kilobee.Scenario, a dict or a path to a scenario file")


def run(scenario, replicates=None, seed=None, threads=None, frame="pandas"):
    """Runs a scenario at its level, as ``kilobee run`` does, and returns a :class:`Result`.

    ``replicates`` and ``seed`` override the file's; ``threads`` defaults to
    every core (results do not depend on it); ``frame`` is the kind of table
    the Result hands out: ``"pandas"`` (default), ``"polars"`` or ``"numpy"``
    (a dict of arrays), checked before anything runs. Integer columns are
    signed 64-bit, ``led`` a pandas categorical of the LED colours. The same scenario and seed give
    the same numbers as the command line. The GIL is released while it runs;
    Ctrl-C stops it after the replicates in flight. A C program that
    crashes, exits or hangs raises :class:`ProgramError`.
    """
    _check_frame(frame)
    s = _scenario(scenario)
    raw = _kilobee.run(s.text, s.file, replicates, seed, threads)
    return Result(raw, frame)


def sweep(scenario, out, shard=None, threads=None):
    """Runs (or resumes) a scenario's ``[sweep]`` into directory ``out``, as ``kilobee sweep``.

    ``shard="K/M"`` runs every M-th task from the K-th. Returns a dict with
    ``points``, ``replicates``, ``done_before``, ``ran`` and ``complete``;
    when complete, ``out/results.csv`` and ``out/points.csv`` are written.
    """
    s = _scenario(scenario)
    points, replicates, done_before, ran, complete = _kilobee.sweep(s.text, s.file, os.fspath(out), shard, threads)
    return {"points": points, "replicates": replicates, "done_before": done_before, "ran": ran, "complete": complete}


def percolation(n=35, radius=None, density=0.028, bot_diameter=3.3, configs=1000, r_min=2.0, r_max=12.0, r_step=0.05,
                bootstrap=200, seed=1, threads=None, frame="pandas"):
    """Clusters of random proximity networks against r_int, as ``kilobee percolation``.

    Returns ``(threshold, table)``: a dict (``r_star``, ``r_star_err``,
    ``eta_star``, ...) and a frame of ``r_int, eta, mean_size, ...`` with
    standard errors. ``radius`` defaults to the one that gives ``density``.
    """
    import math

    if radius is None:
        if not density or density <= 0:
            raise ValueError(f"density = {density}: allowed > 0 (robots per cm^2)")
        radius = math.sqrt(n / (math.pi * density))
    import numpy as np

    out = json.loads(_kilobee.percolation(n, radius, bot_diameter, configs, r_min, r_max, r_step, bootstrap, seed, threads))
    keys = ["r_int", "eta", "mean_size", "mean_size_se", "largest_fraction", "largest_fraction_se", "mean_degree", "mean_degree_se"]
    cols = {key: np.asarray([p[key] for p in out["points"]], dtype=float) for key in keys}
    return out["threshold"], _frame(cols, frame)


def analyse(counts, n=None, transient=50, best=2, bins=36):
    """The analysis of ``kilobee analyse`` for a time series or real robots' LED counts.

    ``counts`` is a path to a CSV file, CSV text, or a DataFrame with the
    columns of ``kilobee count``'s counts.csv (``window, frame, red, green,
    blue, white, total, accepted``; rejected frames are left out),
    ``window, red, green, blue``, ``window, f_0, ..`` or kilobee's
    timeseries. Returns a dict (stationary means, consensus, outcomes,
    JSD, ``left_out``, and ``histograms`` as CSV text).
    """
    file = "<counts>"
    if hasattr(counts, "to_csv"):
        text = counts.to_csv(index=False)
    elif hasattr(counts, "write_csv"):
        text = counts.write_csv()
    elif isinstance(counts, os.PathLike) or (isinstance(counts, str) and "\n" not in counts and os.path.exists(counts)):
        file = os.fspath(counts)
        with open(file, encoding="utf-8") as f:
            text = f.read()
    elif isinstance(counts, str):
        text = counts
    else:
        raise TypeError("counts: allowed a path, CSV text or a DataFrame")
    if isinstance(text, str):
        # pandas writes booleans as True/False; kilobee's files use true/false.
        text = text.replace(",True\n", ",true\n").replace(",False\n", ",false\n")
    return json.loads(_kilobee.analyse(text, file, n, transient, best, bins))
