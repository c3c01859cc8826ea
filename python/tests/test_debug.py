"""`kilobee.debug` (a `kilobee debug` session served from the interpreter)
and `Result.view` (the replay page of `kilobee view`), against the session's
JSON requests (crates/kilobee-debug/src/server.rs) and the run's own frames.
"""

import base64
import json
import re
import socket
import struct
import urllib.error
import urllib.request
from pathlib import Path

import pytest

import kilobee

ROOT = Path(__file__).resolve().parents[2]
GRADIENT = ROOT / "scenarios" / "gradient.toml"


def call(session, method, path, token=True, body=None):
    sep = "&" if "?" in path else "?"
    url = f"http://127.0.0.1:{session.port}{path}" + (f"{sep}token={session.token}" if token else "")
    req = urllib.request.Request(url, method=method, data=body)
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def refused(port):
    with socket.socket() as s:
        s.settimeout(2)
        return s.connect_ex(("127.0.0.1", port)) != 0


def mydata_value(inspection):
    # gradient.c's hop count: the first two bytes of its user data, little-endian.
    globals_ = {g["name"]: g for g in inspection["memory"]["globals"]}
    return int.from_bytes(bytes.fromhex(globals_["mydata"]["hex"])[:2], "little")


def test_a_session_steps_rewinds_and_inspects_over_its_json_requests():
    with kilobee.debug(GRADIENT) as s:
        assert s.running
        info = call(s, "GET", "/api/info")
        assert info["robots"] == 40 and info["last_loop"] == 10 * 800
        assert call(s, "GET", "/api/frame")["loop_index"] == 0
        stepped = call(s, "POST", "/api/step?loops=300")
        assert stepped["stop"]["loop_index"] == 300 and stepped["frame"]["loop_index"] == 300
        at_800 = call(s, "POST", "/api/goto?loop=800")["frame"]
        back = call(s, "POST", "/api/goto?loop=150")["frame"]
        assert back["loop_index"] == 150
        # Back and forward again: the same frame, exactly.
        assert call(s, "POST", "/api/goto?loop=800")["frame"] == at_800
        # The seed (robot 0) holds 0; every robot's botinfo text is its hop count in memory.
        seed = call(s, "GET", "/api/inspect?robot=0")
        assert seed["loop_index"] == 800 and mydata_value(seed) == 0 and seed["botinfo"] == "gradient 0"
        for robot in (1, 17, 39):
            r = call(s, "GET", f"/api/inspect?robot={robot}")
            v = mydata_value(r)
            assert r["botinfo"] == ("gradient none" if v == 0xFFFF else f"gradient {v}"), r["botinfo"]
        # A bad value is 400 naming the field.
        with pytest.raises(urllib.error.HTTPError) as e:
            call(s, "GET", "/api/inspect?robot=40")
        assert e.value.code == 400 and "robot" in json.loads(e.value.read())["error"]
        # Without the token: 403, for the page and the data alike.
        for path in ("/", "/api/info"):
            with pytest.raises(urllib.error.HTTPError) as e:
                call(s, "GET", path, token=False)
            assert e.value.code == 403
        # The page itself, with the token.
        with urllib.request.urlopen(s.url, timeout=30) as r:
            assert "<html" in r.read().decode().lower()
        html = s._repr_html_()
        assert html.startswith("<iframe") and f'src="{s.url}"' in html
        port = s.port
        assert not refused(port)
    # Leaving the block stopped it: the thread ended and the port is free.
    assert not s.running and refused(port)
    s.stop()  # twice does nothing
    # A new session binds the very port.
    with kilobee.debug(GRADIENT, port=port) as again:
        assert again.port == port and call(again, "GET", "/api/frame")["loop_index"] == 0


def test_the_session_is_the_replicate_kilobee_run_runs():
    g = kilobee.Scenario.from_file(GRADIENT).with_(replicates=2)
    r = kilobee.run(g)
    s = kilobee.debug(g, replicate=1, checkpoint_every=300)
    try:
        assert call(s, "GET", "/api/info")["checkpoint_every"] == 300
        t = r.trajectory
        for loop in (100, 700, 1600):
            frame = call(s, "POST", f"/api/goto?loop={loop}")["frame"]
            want = t[(t.replicate == 1) & (t.loop == loop)].sort_values("robot")
            assert [x["led"] for x in frame["robots"]] == list(want.led.astype(str)), loop
    finally:
        s.stop()


def test_starting_does_not_block_and_stop_frees_the_port():
    s = kilobee.debug(GRADIENT, port=0)
    port = s.port
    assert s.url == f"http://127.0.0.1:{port}/?token={s.token}" and len(s.token) == 32
    assert "running" in repr(s)
    s.stop()
    assert refused(port)


def test_the_page_s_quit_ends_the_session():
    s = kilobee.debug(GRADIENT)
    assert call(s, "POST", "/api/quit") == {"quit": True}
    for _ in range(100):
        if not s.running:
            break
        import time

        time.sleep(0.05)
    assert not s.running
    s.stop()  # joins the ended thread and waits for the listener to close
    assert refused(s.port)


def test_show_is_an_ipython_iframe_when_ipython_is_there():
    with kilobee.debug(GRADIENT) as s:
        try:
            import IPython  # noqa: F401
        except ImportError:
            with pytest.raises(ImportError):
                s.show()
        else:
            f = s.show(width=800, height=600)
            assert f.src == s.url and f.width == 800 and f.height == 600


def test_bad_sessions_raise_the_command_s_message_before_a_thread_starts():
    import threading

    before = threading.active_count()
    g = kilobee.Scenario.from_file(GRADIENT)
    with pytest.raises(kilobee.ScenarioError, match=r"^replicate = 1: allowed 0..=0"):
        kilobee.debug(g, replicate=1)
    with pytest.raises(kilobee.ScenarioError, match=r"^checkpoint_every = 0: allowed 1 or more loops"):
        kilobee.debug(g, checkpoint_every=0)
    with pytest.raises(kilobee.ScenarioError, match=r'level = "well-mixed": kilobee debug runs kilobots-level'):
        kilobee.debug(ROOT / "scenarios" / "symmetric.toml")
    with pytest.raises(kilobee.ScenarioError, match="swarm.n"):
        kilobee.debug(g.with_(**{"swarm.n": 0}))
    with pytest.raises(TypeError):
        kilobee.debug(42)
    assert threading.active_count() == before
    # The same words as the command line (which names the flag).
    p = kilobee_cli("debug", GRADIENT, "--replicate", "1", "--no-open")
    assert p.returncode == 2 and "--replicate = 1: allowed 0..=0" in p.stderr


def kilobee_cli(*args):
    import os
    import subprocess

    binary = os.environ.get("KILOBEE_BIN", str(ROOT / "target" / "release" / "kilobee"))
    return subprocess.run([binary, *map(str, args)], capture_output=True, text=True, timeout=60)


def page_data(html):
    # The page's data: facts and every replicate's arrays (kilobee-view's page.rs).
    m = re.search(r'"facts":\{.*?"n":(\d+)', html)
    loops = re.search(r'"replicate":(\d+),"frames":(\d+),"loops":"([A-Za-z0-9+/=]*)"', html)
    raw = base64.b64decode(loops.group(3))
    return int(m.group(1)), int(loops.group(1)), int(loops.group(2)), list(struct.unpack(f"<{len(raw) // 4}I", raw))


@pytest.mark.parametrize("written", [False, True])
def test_result_view_is_the_replay_page_of_the_run(tmp_path, written):
    out = tmp_path / "run" if written else None
    r = kilobee.run(GRADIENT, out=out)
    page = r.view(width=900, height=500)
    n, replicate, frames, loops = page_data(page.html)
    want = sorted(set(r.trajectory.loop))
    assert (n, replicate, frames, loops) == (40, 0, len(want), want)
    assert (page.robots, page.replicates, page.frames) == (40, 1, len(want))
    inline = page._repr_html_()
    assert inline.startswith("<iframe srcdoc=") and "width: 900px; height: 500px" in inline
    assert "&quot;facts&quot;" in inline and '"facts"' not in inline  # escaped into the attribute
    saved = page.save(tmp_path / "view.html")
    assert Path(saved).read_text(encoding="utf-8") == page.html
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    if written:
        # The same page `kilobee view` writes.
        p = kilobee_cli("view", out, "--out", tmp_path / "cli.html")
        assert p.returncode == 0, p.stderr
        assert (tmp_path / "cli.html").read_text(encoding="utf-8") == page.html


def test_result_view_without_a_trajectory_raises_the_command_s_message(tmp_path):
    g = kilobee.Scenario.from_file(GRADIENT).with_(**{"record.trajectory_every": 0})
    r = kilobee.run(g)
    with pytest.raises(kilobee.ScenarioError, match=r"has no trajectory: set `\[record\] trajectory_every`"):
        r.view()
    r = kilobee.run(g, out=tmp_path / "run")
    with pytest.raises(kilobee.ScenarioError, match=r"run has no trajectory: set `\[record\] trajectory_every`"):
        r.view()
    p = kilobee_cli("view", tmp_path / "run")
    assert p.returncode == 2 and "has no trajectory: set `[record] trajectory_every`" in p.stderr
    w = kilobee.run(ROOT / "scenarios" / "symmetric.toml", replicates=1)
    with pytest.raises(kilobee.ScenarioError, match="has no positions to show"):
        w.view()
