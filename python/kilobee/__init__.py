"""kilobee from Python: honeybee-like collective decisions in Kilobot swarms.

The same scenario files, levels and numbers as the ``kilobee`` command, with
results as pandas (or polars) frames::

    import kilobee
    s = kilobee.Scenario.from_file("scenarios/symmetric.toml")
    r = kilobee.run(s.with_(**{"model.lambda": 0.3}), replicates=20, seed=1)
    r.timeseries          # DataFrame: replicate, window, f_0, f_1, f_2
    r.summary["stationary"]["mean"]
    kilobee.run(s, out="out/symmetric")   # also the run directory of `kilobee run`

Functions: :func:`run`, :func:`sweep`, :func:`percolation`, :func:`analyse`,
:func:`debug` (a ``kilobee debug`` session, inline in Jupyter), and
:mod:`kilobee.mean_field` (``stationary``, ``crossover``, ``integrate``).
:meth:`Result.view` is a recorded run's replay page, inline too.
Long calls release the GIL and stop at the next replicate on Ctrl-C. The
wheel also installs the ``kilobee`` command (the Rust command line itself).

Time in the frames has one name per unit: ``window`` counts decision windows
(a time-series row at every level, a detection, a contact network), ``loop``
counts the emulated robots' loops (trajectory, serial lines, botinfo texts),
and every row with a ``loop`` also has its ``window``,
``loop // decision.window``. The CSV files keep their own columns
(timeseries.csv says ``step``), since other tools read them.

Robots running a C program (``decision.controller = "c"``) run in child
processes of this interpreter (program hosts): a program that crashes,
calls ``exit()`` or hangs in one call for longer than the call time limit
(``KILOBEE_CALL_TIMEOUT`` seconds, default 10) raises :class:`ProgramError`
and the interpreter carries on.
"""

import html
import json
import math
import os
import sys
import tempfile

from . import _kilobee
from . import mean_field
from ._kilobee import ProgramError, ScenarioError

__all__ = [
    "Scenario", "ScenarioError", "ProgramError", "Result", "Analysis", "run", "sweep", "percolation", "analyse",
    "debug", "DebugSession", "ReplayPage", "mean_field", "__version__",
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
    axes name them.

    Parameters
    ----------
    text : str
        The scenario as TOML text.
    file : str or path, default "<scenario>"
        The name messages give it; relative paths in the scenario (positions,
        programs) are relative to its directory.

    Attributes
    ----------
    text : str
        The TOML text as given.
    file : str
        The file name.
    resolved : str
        The resolved scenario (every default filled in) as TOML.

    Raises
    ------
    ScenarioError
        A refused scenario (a ``ValueError``), with the command line's
        one-line message naming the field, the value and the allowed range.
    """

    def __init__(self, text, file="<scenario>"):
        self.text = text
        self.file = str(file)
        # Refused scenarios fail here, not at run time.
        self.resolved = _kilobee.resolve(self.text, self.file)

    @classmethod
    def from_file(cls, path):
        """Reads a scenario file.

        Parameters
        ----------
        path : str or path
            The TOML file; relative paths in it (positions, programs) are
            relative to its directory.

        Returns
        -------
        Scenario

        Raises
        ------
        ScenarioError
            The file cannot be read, or kilobee refuses it.
        """
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ScenarioError(f"cannot read scenario {path}: {e.strerror}") from None
        return cls(text, path)

    @classmethod
    def from_toml(cls, text, file="<string>"):
        """A scenario from TOML text.

        Parameters
        ----------
        text : str
            The scenario as TOML.
        file : str, default "<string>"
            The name messages give it (and the directory relative paths start from).

        Returns
        -------
        Scenario

        Raises
        ------
        ScenarioError
            kilobee refuses the scenario.
        """
        return cls(text, file)

    @classmethod
    def from_dict(cls, d, file="<dict>"):
        """A scenario from a dict of sections.

        Parameters
        ----------
        d : dict
            The sections and keys of a scenario file, e.g.
            ``{"model": {"lambda": 0.6, "sites": [...]}, ...}``.
        file : str, default "<dict>"
            The name messages give it.

        Returns
        -------
        Scenario

        Raises
        ------
        ScenarioError
            A value has no TOML form (None), or kilobee refuses the scenario.
        """
        return cls(_kilobee.dict_to_toml(json.dumps(d)), file)

    def with_(self, **edits):
        """A copy with keys set by dotted paths, as sweep axes name them.

        Parameters
        ----------
        **edits
            ``"dotted.path": value`` pairs, e.g. ``s.with_(**{"model.lambda": 0.3,
            "model.sites.1.quality": 12})`` (list items by index).

        Returns
        -------
        Scenario
            A new scenario; this one is unchanged.

        Raises
        ------
        ScenarioError
            A path that names no key, or a value kilobee refuses.
        """
        pairs = [(path, json.dumps(value)) for path, value in edits.items()]
        return Scenario(_kilobee.edit(self.text, self.file, pairs), self.file)

    def to_toml(self):
        """The scenario with every default filled in.

        Returns
        -------
        str
            TOML: what ``kilobee run`` writes as scenario.toml (without the
            ``kilobee_version`` and program digests a run adds).
        """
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

    # Signed 64-bit integers in every frame: ``ts.window - 100`` stays a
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
    """The result of :func:`run`: the summary and the recorded tables as frames.

    Frames are pandas by default, polars with ``frame="polars"``, a dict of
    NumPy arrays with ``frame="numpy"``; integer columns are signed 64-bit,
    ``led`` a pandas categorical of the LED colours. Tables a run does not
    record are None. Time has one name per unit (see the package's doc):

    ==============  ======================================================  =================
    frame           columns                                                 CSV file
    ==============  ======================================================  =================
    ``timeseries``  ``replicate, window, f_0..f_k`` (without a model:       timeseries.csv
                    ``replicate, window, off, red, .., cyan``)              (``step``)
    ``detections``  ``replicate, window, robot, detected, site_1..site_k``  detections.csv
    ``trajectory``  ``replicate, loop, window, robot, x, y, heading, led``  trajectory.csv
                    (quenched: ``replicate, window, robot, ..``)
    ``contacts``    ``replicate, window, delta_t, i, j, distance``          contacts.csv
    ``serial``      ``replicate, loop, window, robot, line``                serial.csv
    ``botinfo``     ``replicate, loop, window, robot, text``                botinfo.csv
    ==============  ======================================================  =================

    ``window`` is a time-series row's index at every level: a decision
    window of the emulated robots, one synchronous update at the well-mixed
    and quenched levels (which stands for a window), and the whole times
    ``t = 0, 1, ..`` of the mean-field equations (in the unit of the dance
    durations ``q_j``). Row ``window = w`` is the state at loop
    ``w * decision.window``; a row with a ``loop`` has
    ``window = loop // decision.window``, so it lies between the time-series
    rows ``w`` and ``w + 1``.

    A run without a ``[model]`` (kilobots level) counts what a camera sees:
    ``k`` is None, ``colours`` names the LED colours and ``summary["colours"]``
    holds the mean, std and sem of each colour's count
    (``pandas.DataFrame(r.summary["colours"])``).

    Results come from :func:`run`, not from building one by hand.

    Parameters
    ----------
    raw : dict
        The extension module's columns of the run.
    frame : {"pandas", "polars", "numpy"}
        The kind of table the properties hand out.
    source : tuple, optional
        ``(scenario, replicates, seed, out)`` of the run, for :meth:`view`.

    Attributes
    ----------
    summary : dict
        The keys of summary.json.
    level : str
        The level that ran.
    k : int or None
        The number of sites (None without a model).
    colours : list of str or None
        The LED colours counted, without a model.
    frame : str
        The kind of table handed out.
    """

    def __init__(self, raw, frame, source=None):
        _check_frame(frame)
        self._raw = raw
        self._source = source
        self.frame = frame
        self.summary = json.loads(raw["summary"])
        self.level = raw["level"]
        self.k = raw["k"]
        self.colours = raw.get("colours")

    def _with_window(self, cols):
        # Each loop's decision window: rows with a loop join the time series on it.
        r = self._raw
        out = {}
        for name, col in cols.items():
            out[name] = col
            if name == "loop":
                out["window"] = col // r["window_loops"]
        return out

    @property
    def timeseries(self):
        """The fractions (or camera counts) per replicate and window: timeseries.csv's rows.

        Returns
        -------
        frame
            ``replicate, window, f_0..f_k``; without a model
            ``replicate, window, off, red, .., cyan`` (robots per colour).
        """
        r = self._raw
        cols = {"replicate": r["ts_replicate"], "window": r["ts_step"]}
        if self.colours is not None:
            for j, name in enumerate(self.colours):
                cols[name] = r["ts_counts"][:, j]
        else:
            for j in range(self.k + 1):
                cols[f"f_{j}"] = r["ts_f"][:, j]
        return _frame(cols, self.frame)

    @property
    def detections(self):
        """Distinct robots each uncommitted robot heard per window: detections.csv's rows.

        Returns
        -------
        frame or None
            ``replicate, window, robot, detected, site_1..site_k`` (no site
            columns without a model); None below the kilobots level.
        """
        r = self._raw
        if "det_window" not in r:
            return None
        cols = {"replicate": r["det_replicate"], "window": r["det_window"], "robot": r["det_robot"], "detected": r["det_detected"]}
        for j in range(self.k or 0):
            cols[f"site_{j + 1}"] = r["det_sites"][:, j]
        return _frame(cols, self.frame)

    @property
    def trajectory(self):
        """Positions, headings and LEDs every ``record.trajectory_every`` loops: trajectory.csv's rows.

        Returns
        -------
        frame or None
            ``replicate, loop, window, robot, x, y, heading, led`` (x, y in
            cm from the arena centre, heading in radians, ``led`` a
            categorical); at the quenched level, where there are no loops,
            ``replicate, window, robot, ..`` (the step, heading 0, the LED
            of the state's colour). None when not recorded.
        """
        r = self._raw
        if "tr_loop" not in r:
            return None
        time = {"loop": r["tr_loop"]} if "window_loops" in r else {"window": r["tr_loop"]}
        cols = {
            "replicate": r["tr_replicate"],
            **time,
            "robot": r["tr_robot"],
            "x": r["tr_x"],
            "y": r["tr_y"],
            "heading": r["tr_heading"],
            "led": r["tr_led"],
        }
        return _frame(self._with_window(cols), self.frame)

    @property
    def contacts(self):
        """The time-integrated contact networks (``record.contacts_delta_t``): contacts.csv's rows.

        Returns
        -------
        frame or None
            ``replicate, window, delta_t, i, j, distance``: one row per link
            ``i < j`` of the network over the last ``delta_t`` loops of
            ``window`` (0: the snapshot at its end), with the smallest
            centre distance reached in cm. None when not recorded.
        """
        r = self._raw
        if "ct_window" not in r:
            return None
        cols = {name: r["ct_" + name] for name in ("replicate", "window", "delta_t", "i", "j", "distance")}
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
        return _frame(self._with_window(cols), self.frame)

    @property
    def serial(self):
        """C programs: every line a robot printed (kilolib's debug.h): serial.csv's rows.

        Returns
        -------
        frame or None
            ``replicate, loop, window, robot, line``; None when no robot runs a C program.
        """
        return self._text("serial", "line")

    @property
    def botinfo(self):
        """C programs with a trajectory: each robot's botinfo text at each frame: botinfo.csv's rows.

        Returns
        -------
        frame or None
            ``replicate, loop, window, robot, text``; None otherwise.
        """
        return self._text("botinfo", "text")

    def view(self, width="100%", height=700):
        """The replay page of this run (``kilobee view``), to show inline in Jupyter.

        The page is the one ``kilobee view DIR`` writes, built by the same
        code from the run directory: ``out`` when the run wrote one,
        otherwise a temporary directory written by a second pass of the same
        replicates with the command's code (the same data as this Result's
        trajectory), removed afterwards.

        Parameters
        ----------
        width : int or str, default "100%"
            The inline frame's width (pixels, or a CSS length).
        height : int or str, default 700
            The inline frame's height.

        Returns
        -------
        ReplayPage
            ``.html`` (the page), ``.save(path)``, and an inline frame in Jupyter.

        Raises
        ------
        ScenarioError
            The run has nothing to show: a level without positions, or no
            trajectory (set ``[record] trajectory_every``), with the command's message.
        ValueError
            A Result not made by :func:`run`.
        RuntimeError
            The run directory cannot be written or read.
        """
        if self._source is None:
            raise ValueError("this Result has no scenario to view: make it with kilobee.run(...)")
        scenario, replicates, seed, out = self._source
        if out is not None:
            return ReplayPage(*_kilobee.view_page(os.fspath(out)), width=width, height=height)
        # Refused before a second pass runs, in the words of `kilobee view`.
        _kilobee.view_check(scenario.text, scenario.file)
        with tempfile.TemporaryDirectory(prefix="kilobee-view-") as tmp:
            run_dir = os.path.join(tmp, "run")
            _kilobee.run_dir(scenario.text, scenario.file, run_dir, replicates, seed, None)
            return ReplayPage(*_kilobee.view_page(run_dir), width=width, height=height)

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


def run(scenario, replicates=None, seed=None, threads=None, frame="pandas", out=None):
    """Runs a scenario at its level, as ``kilobee run`` does.

    The same scenario and seed give the same numbers as the command line.
    The GIL is released while it runs; Ctrl-C stops it after the replicates
    in flight.

    Parameters
    ----------
    scenario : Scenario, dict or path
        What to run: a :class:`Scenario`, a dict of sections or a scenario file.
    replicates : int, optional
        Overrides the scenario's ``replicates``.
    seed : int, optional
        Overrides the scenario's ``seed``.
    threads : int, optional
        Worker threads (default: every core); results do not depend on it.
    frame : {"pandas", "polars", "numpy"}, default "pandas"
        The kind of table the Result hands out (``"numpy"``: a dict of
        arrays); checked before anything runs.
    out : str or path, optional
        Also write the run directory of ``kilobee run SCENARIO --out DIR``
        here, with the command's own code: the same files, byte for byte
        (scenario.toml the resolved scenario that ran, edits included), for
        ``kilobee view`` and other tools. The directory is written by a second
        pass of the same replicates after the frames' pass (the run takes
        twice as long), and committed atomically; Ctrl-C in that pass stops
        robots' C programs at once and Rust controllers after the pass.

    Returns
    -------
    Result
        The summary and the frames (:class:`Result` lists their columns).

    Raises
    ------
    ValueError
        ``frame`` or ``threads`` out of range.
    TypeError
        ``scenario`` is none of the kinds above.
    ScenarioError
        A refused scenario, a program that does not build, a configuration
        that cannot be placed, ``out`` holding a sweep.
    ProgramError
        A robot's C program crashed, called ``exit()`` or hung.
    KeyboardInterrupt
        Ctrl-C.
    RuntimeError
        ``out`` cannot be written.
    """
    _check_frame(frame)
    s = _scenario(scenario)
    raw = _kilobee.run(s.text, s.file, replicates, seed, threads)
    if out is not None:
        _kilobee.run_dir(s.text, s.file, os.fspath(out), replicates, seed, threads)
    return Result(raw, frame, source=(s, replicates, seed, out))


def _size(v):
    return f"{v}px" if isinstance(v, (int, float)) else str(v)


class ReplayPage:
    """A run's replay page (the HTML of ``kilobee view``), shown inline in Jupyter.

    Pages come from :meth:`Result.view`, not from building one by hand.

    Parameters
    ----------
    html : str
        The self-contained page.
    robots : int
        Robots in the run.
    replicates : int
        Replicates in the page.
    frames : int
        Recorded frames, every replicate together.
    width : int or str, default "100%"
        The inline frame's width (pixels, or a CSS length).
    height : int or str, default 700
        The inline frame's height.

    Attributes
    ----------
    html, robots, replicates, frames, width, height
        As given.
    """

    def __init__(self, html, robots, replicates, frames, width="100%", height=700):
        self.html = html
        self.robots = robots
        self.replicates = replicates
        self.frames = frames
        self.width = width
        self.height = height

    def save(self, path):
        """Writes the page to a file, as ``kilobee view --out PATH``.

        Written beside its final name, then renamed: never a half-written page.

        Parameters
        ----------
        path : str or path
            The HTML file.

        Returns
        -------
        str
            The path written.

        Raises
        ------
        OSError
            The file cannot be written.
        """
        path = os.fspath(path)
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=os.path.dirname(os.path.abspath(path)))
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(self.html)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.remove(tmp)
            raise
        return path

    def _repr_html_(self):
        # srcdoc: the page travels inside the notebook, no file or server needed.
        return (
            f'<iframe srcdoc="{html.escape(self.html, quote=True)}" '
            f'style="width: {_size(self.width)}; height: {_size(self.height)}; border: 0"></iframe>'
        )

    def __repr__(self):
        return f"<kilobee.ReplayPage: {self.robots} robots, {self.replicates} replicate(s), {self.frames} frames>"


class DebugSession:
    """A running ``kilobee debug`` session: one replicate behind a local page.

    The session lives on a thread of this interpreter that serves the page
    and its JSON requests on 127.0.0.1 (every request carrying the session's
    token; docs/debug.md lists them); C programs run in this process, on that
    thread. In Jupyter the session shows inline (an IFrame of :attr:`url`).
    Stop it with :meth:`stop` or a ``with`` block: the port and the thread are
    freed on return. Sessions come from :func:`debug`.

    Parameters
    ----------
    server : object
        The extension module's server.

    Attributes
    ----------
    url : str
        The page's address, token included (only it drives the session).
    port : int
        The port on 127.0.0.1.
    token : str
        The session's token (``?token=`` or the ``X-Kilobee-Token`` header).
    """

    def __init__(self, server):
        self._server = server
        self.url = server.url
        self.port = server.port
        self.token = self.url.split("token=", 1)[1]

    @property
    def running(self):
        """Whether the server still answers.

        Returns
        -------
        bool
            False after :meth:`stop` or the page's quit.
        """
        return self._server.running

    def stop(self):
        """Ends the session: within 200 ms the server stops, and its port and thread are freed.

        Stopping a stopped session does nothing.

        Returns
        -------
        None

        Raises
        ------
        RuntimeError
            The server's socket had failed.
        """
        self._server.stop()

    def show(self, width="100%", height=700):
        """The page as an IPython IFrame, for a notebook cell's output.

        Parameters
        ----------
        width : int or str, default "100%"
            The frame's width (pixels, or a CSS length).
        height : int or str, default 700
            The frame's height.

        Returns
        -------
        IPython.display.IFrame

        Raises
        ------
        ImportError
            IPython is not installed (outside Jupyter: open :attr:`url` in a browser).
        """
        from IPython.display import IFrame

        return IFrame(self.url, width=width, height=height)

    def _repr_html_(self):
        return (
            f'<iframe src="{html.escape(self.url, quote=True)}" '
            f'style="width: 100%; height: 700px; border: 0"></iframe>'
        )

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def __repr__(self):
        state = "running" if self.running else "stopped"
        return f"<kilobee.DebugSession {state} at {self.url}>"


def debug(scenario, replicate=0, checkpoint_every=None, port=0, open=False):
    """Starts a ``kilobee debug`` session of a kilobots scenario, served from this interpreter.

    Returns at once with the session running on a background thread (the
    interpreter stays free); show it inline in Jupyter (the session's
    ``_repr_html_`` is an IFrame, :meth:`DebugSession.show` an IPython one)
    or open :attr:`DebugSession.url` in a browser. Step, rewind, set
    breakpoints and inspect robots from the page, or over its JSON requests.

    Parameters
    ----------
    scenario : Scenario, dict or path
        A kilobots-level scenario, as :func:`run` takes it (edits with
        :meth:`Scenario.with_`).
    replicate : int, default 0
        The replicate to debug (the one ``kilobee run`` runs as that replicate).
    checkpoint_every : int, optional
        Loops between checkpoints of the whole swarm (a rewind replays at
        most this many minus one loops); default the command's.
    port : int, default 0
        The port on 127.0.0.1 (0: a free one).
    open : bool, default False
        Also open the page in the system's browser.

    Returns
    -------
    DebugSession
        ``.url`` (with its token), ``.stop()``, ``.show()``; a context manager.

    Raises
    ------
    TypeError
        ``scenario`` is none of the kinds above.
    ScenarioError
        A refused scenario, a level other than kilobots, ``replicate`` or
        ``checkpoint_every`` out of range, a program that does not build, a
        port that cannot be bound: the command's one-line message, raised
        before any thread starts.
    """
    s = _scenario(scenario)
    session = DebugSession(_kilobee.debug_start(s.text, s.file, replicate, checkpoint_every, port))
    if open:
        import webbrowser

        webbrowser.open(session.url)
    return session


def sweep(scenario, out, shard=None, threads=None):
    """Runs (or resumes) a scenario's ``[sweep]`` into a directory, as ``kilobee sweep``.

    Parameters
    ----------
    scenario : Scenario, dict or path
        A scenario with a ``[sweep]`` table.
    out : str or path
        The sweep's directory; tasks already there are not run again.
    shard : str, optional
        ``"K/M"``: run every M-th task from the K-th (default: all).
    threads : int, optional
        Worker threads (default: every core).

    Returns
    -------
    dict
        ``points``, ``replicates``, ``done_before``, ``ran`` and
        ``complete``; when complete, ``out/results.csv`` and
        ``out/points.csv`` are written.

    Raises
    ------
    ScenarioError
        A refused scenario or axis, or ``out`` holding another scenario's sweep.
    ValueError
        ``shard`` or ``threads`` out of range.
    ProgramError
        A robot's C program crashed, called ``exit()`` or hung.
    RuntimeError
        ``out`` cannot be written.
    """
    s = _scenario(scenario)
    points, replicates, done_before, ran, complete = _kilobee.sweep(s.text, s.file, os.fspath(out), shard, threads)
    return {"points": points, "replicates": replicates, "done_before": done_before, "ran": ran, "complete": complete}


def percolation(n=35, radius=None, density=0.028, bot_diameter=3.3, configs=1000, r_min=2.0, r_max=12.0, r_step=0.05,
                bootstrap=200, seed=1, threads=None, frame="pandas"):
    """Clusters of random proximity networks against r_int, as ``kilobee percolation``.

    Parameters
    ----------
    n : int, default 35
        Robots per configuration.
    radius : float, optional
        Arena radius, cm; defaults to the one that gives ``density``.
    density : float, default 0.028
        Robots per cm^2, when ``radius`` is not given.
    bot_diameter : float, default 3.3
        Robot diameter, cm.
    configs : int, default 1000
        Random configurations averaged over.
    r_min, r_max, r_step : float
        The interaction radii r_int, cm: ``r_min, r_min + r_step, .., r_max``.
    bootstrap : int, default 200
        Bootstrap resamples for the threshold's error.
    seed : int, default 1
        The placements' seed.
    threads : int, optional
        Worker threads (default: every core).
    frame : {"pandas", "polars", "numpy"}, default "pandas"
        The kind of table returned.

    Returns
    -------
    (dict, frame)
        The threshold (``r_star``, ``r_star_err``, ``eta_star``, ...) and a
        frame of percolation.csv's columns ``r_int, eta, mean_size, ...``
        with standard errors.

    Raises
    ------
    ValueError
        A value out of range (named with its allowed range).
    """
    import math

    _check_frame(frame)
    if radius is None:
        if not density or density <= 0:
            raise ValueError(f"density = {density}: allowed > 0 (robots per cm^2)")
        radius = math.sqrt(n / (math.pi * density))
    import numpy as np

    out = json.loads(_kilobee.percolation(n, radius, bot_diameter, configs, r_min, r_max, r_step, bootstrap, seed, threads))
    keys = ["r_int", "eta", "mean_size", "mean_size_se", "largest_fraction", "largest_fraction_se", "mean_degree", "mean_degree_se"]
    cols = {key: np.asarray([p[key] for p in out["points"]], dtype=float) for key in keys}
    return out["threshold"], _frame(cols, frame)


class Analysis:
    """The result of :func:`analyse`: what ``kilobee analyse`` prints, with its tables as frames.

    Analyses come from :func:`analyse`, not from building one by hand.

    Parameters
    ----------
    raw : dict
        The analysis as the extension module returns it.
    frame : {"pandas", "polars", "numpy"}
        The kind of table the attributes hold.

    Attributes
    ----------
    summary : dict
        The JSON of ``kilobee analyse`` (and of ``--out``'s analysis.json).
    stationary : frame
        One row per state: ``state`` (0 uncommitted, j site j), ``mean``,
        ``std`` and ``sem`` of the stationary fraction f_j (``sem`` NaN with
        one replicate).
    histograms : frame
        histograms.csv's columns: ``f`` (bin centres) and ``p_0..p_k``
        (P(f_j) per bin).
    outcomes : frame
        ``outcome`` (strong_j, simple_j, draw) and ``frequency``.
    consensus : dict
        ``mean``, ``std`` and ``sem`` of the consensus Q.
    jsd_f1_f2 : float or None
        Jensen–Shannon divergence between P(f_1) and P(f_2) (two sites), nats.
    replicates, samples, transient, left_out : int
        Replicates, time points analysed, time points left out at the start
        of each replicate, frames left out because ``kilobee count`` rejected them.
    """

    def __init__(self, raw, frame):
        import numpy as np

        _check_frame(frame)
        hist = raw.pop("histograms")
        self.summary = raw
        self.frame = frame
        self.consensus = raw["consensus"]
        self.jsd_f1_f2 = raw.get("jsd_f1_f2")
        for key in ("replicates", "samples", "transient", "left_out"):
            setattr(self, key, raw[key])
        st = raw["stationary"]
        k1 = len(st["mean"])
        sem = st["sem"] if st["sem"] is not None else [math.nan] * k1
        self.stationary = _frame(
            {
                "state": np.arange(k1, dtype=np.int64),
                "mean": np.asarray(st["mean"], dtype=float),
                "std": np.asarray(st["std"], dtype=float),
                "sem": np.asarray(sem, dtype=float),
            },
            frame,
        )
        cols = {"f": np.asarray(hist["f"], dtype=float)}
        for j, p in enumerate(hist["p"]):
            cols[f"p_{j}"] = np.asarray(p, dtype=float)
        self.histograms = _frame(cols, frame)
        names = list(raw["outcomes"])
        self.outcomes = _frame(
            {"outcome": np.asarray(names, dtype=object), "frequency": np.asarray([raw["outcomes"][o] for o in names], dtype=float)},
            frame,
        )

    def __repr__(self):
        return f"<kilobee.Analysis: {self.replicates} replicate(s), {self.samples} samples, Q = {self.consensus['mean']}>"


def _csv_for_analyse(counts):
    # kilobee's own time series reads back as timeseries.csv (whose time column is `step`).
    if hasattr(counts, "to_csv"):
        if list(counts.columns[:3]) == ["replicate", "window", "f_0"]:
            counts = counts.rename(columns={"window": "step"})
        return counts.to_csv(index=False)
    if hasattr(counts, "write_csv"):
        if list(counts.columns[:3]) == ["replicate", "window", "f_0"]:
            counts = counts.rename({"window": "step"})
        return counts.write_csv()
    return None


def analyse(counts, n=None, transient=50, best=2, bins=36, frame="pandas"):
    """The analysis of ``kilobee analyse`` for a time series or real robots' LED counts.

    Parameters
    ----------
    counts : str, path or frame
        A path to a CSV file, CSV text, or a pandas or polars frame: the
        columns of ``kilobee count``'s counts.csv (``window, frame, red,
        green, blue, white, total, accepted, reason``, or without
        ``reason`` as earlier versions wrote it; rejected frames are left
        out), ``window, red, green, blue``, ``window, f_0, ..``, or kilobee's
        time series (timeseries.csv, or :attr:`Result.timeseries`).
    n : int, optional
        Robots per experiment: divides LED counts and gives exact histogram
        bins k/N.
    transient : int, default 50
        Time points (windows) left out at the start of each replicate.
    best : int, default 2
        The best site (1-based) for the consensus Q.
    bins : int, default 36
        Equal histogram bins on [0, 1] when ``n`` is not given.
    frame : {"pandas", "polars", "numpy"}, default "pandas"
        The kind of table the Analysis holds.

    Returns
    -------
    Analysis
        ``summary`` (the command's JSON), the frames ``stationary``,
        ``histograms`` and ``outcomes``, and the consensus.

    Raises
    ------
    TypeError
        ``counts`` is none of the kinds above.
    ValueError
        An unreadable series, or a value out of range (named with its allowed range).
    """
    _check_frame(frame)
    file = "<counts>"
    text = _csv_for_analyse(counts)
    if text is not None:
        pass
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
    return Analysis(json.loads(_kilobee.analyse(text, file, n, transient, best, bins)), frame)
