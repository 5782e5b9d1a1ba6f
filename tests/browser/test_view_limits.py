"""volcast view against misuse (engine/python/volcast_view.py, volcast_view_checks.py,
volcast_view_guard.py): views the renderer would refuse answered and the session kept,
connections capped and idle ones closed, the token on no command line, Host and Origin
checked, sessions and view sizes capped, superseded frames cancelled, volumes of extreme
values, a browser command that stays in the foreground.
"""
import asyncio
import http.client
import io
import json
import os
import resource
import signal
import socket
import stat
import time
import urllib.parse

import numpy as np
import pytest

from conftest import Viewer, wait_for
from test_view_server import frame_header, session, status

import volcast

if os.environ.get("CI"):
    import aiohttp  # (CI installs it: its absence is a failure there)
else:
    aiohttp = pytest.importorskip("aiohttp")


def write_scene(tmp_path, name, scene):
    path = tmp_path / name
    path.write_text(json.dumps(scene))
    return str(path)


async def receive(ws, timeout):
    """The next message, within `timeout` seconds in all (ws.receive's own timeout restarts
    at each of the server's heartbeat pings)"""
    return await asyncio.wait_for(ws.receive(), timeout)


async def reply(ws, timeout=60):
    """The next text message (frames before it skipped)"""
    while True:
        m = await receive(ws, timeout)
        if m.type == aiohttp.WSMsgType.TEXT:
            return json.loads(m.data)
        assert m.type == aiohttp.WSMsgType.BINARY, m


async def next_frame(ws, timeout=120):
    """The next frame's header; an error message fails"""
    while True:
        m = await receive(ws, timeout)
        if m.type == aiohttp.WSMsgType.BINARY:
            return frame_header(m.data)
        assert m.type == aiohttp.WSMsgType.TEXT, m
        msg = json.loads(m.data)
        assert msg["type"] != "error", msg


async def frame_of(ws, seq, timeout=120):
    """The first frame of view `seq` (frames of older views skipped)"""
    while True:
        h = await next_frame(ws, timeout)
        if h["seq"] == seq:
            return h


# --- 1: views that pass the message checks but that the renderer refuses -------------------

def assert_a_frame_renders(v):
    """A new session of viewer `v` gets the frame of a 32x32 view."""
    async def run():
        s, ws, hello = await session(v)
        await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32]})
        assert (await next_frame(ws))["seq"] == 1
        await ws.close()
        await s.close()
    asyncio.run(run())


def test_views_the_renderer_would_refuse_are_answered_with_the_key_and_change_nothing(viewer):
    async def run():
        s, ws, hello = await session(viewer)
        await ws.send_json({"type": "state", "seq": 1, "viewport": [48, 48]})
        assert (await next_frame(ws))["seq"] == 1
        # -> each refused with its key and value, as the renderer would refuse its frame (float's
        # range: the OpenCL renderer's; the others: every renderer's)
        float_only = [({"camera": {"eye": [1e35, 0, 0]}}, "camera.eye", "1e+35"),
                      ({"camera": {"projection": "orthographic", "view_height": 1e-300}}, "camera.view_height", "1e-300")]
        for part, key, value in (float_only if hello["device"] != "scalar" else []) + [
                                 ({"render": {"step": 1e-7}}, "render.step", "1e-07"),
                                 ({"render": {"background": [1e31, 0, 0]}}, "render.background", "1e+31"),
                                 ({"transfer": {"points": [[0, 1e300, 0, 0, 0.5], [1, 1, 1, 1, 1]]}},
                                  "transfer.points[0]", "1e+300")]:
            await ws.send_json(dict({"type": "state", "seq": 2}, **part))
            m = await reply(ws)
            assert m["type"] == "error" and m["message"].startswith(key) and value in m["message"], (part, m)
        # and the view is as it was: the next one renders
        await ws.send_json({"type": "state", "seq": 3, "camera": {"eye": [80, -60, 60]}})
        h = await frame_of(ws, 3)
        assert h["kind"] == "full" and h["width"] == 48
        await ws.close()
        await s.close()
    asyncio.run(run())


def test_a_frame_that_fails_is_answered_and_logged_and_later_views_render(tmp_path):
    # Functions by label whose colour (5e29) float keeps unshaded but not lit by a light of
    # intensity 10 (10 x kd 0.7 x 5e29 > 1e30): the module does not show the viewer those
    # functions, so the renderer alone refuses the shaded frame, when it starts
    scene = {"volume": {"generator": "paper", "dims": [24, 24, 24]},
             "label_volume": {"generator": "paper", "dims": [24, 24, 24]},
             "transfer": {"by_label": {"0": {"points": [[0, 5e29, 5e29, 5e29, 0.05], [3, 5e29, 5e29, 5e29, 0.3]]}}},
             "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8], "intensity": [10, 10, 10]}],
             "render": {"shading": False}}
    path = write_scene(tmp_path, "labels.json", scene)
    v = Viewer([path, "--passes", "0"], str(tmp_path))
    try:
        async def run():
            s, ws, hello = await session(v)
            # (functions by label take every mode the page offers, docs/model.md section 5(g))
            assert "mode" not in hello["locked"] and "mode" not in hello["refused"], hello
            await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32]})
            assert (await next_frame(ws))["seq"] == 1
            # -> the frame fails: an error naming the view and the renderer's reason
            await ws.send_json({"type": "state", "seq": 2, "render": {"shading": True}})
            m = await reply(ws)
            assert m["type"] == "error" and m["seq"] == 2 and "frame of this view failed" in m["message"] \
                and "lights[0].intensity" in m["message"], m
            # -> and the session lives: the next view renders (unshaded again: the view went back)
            await ws.send_json({"type": "state", "seq": 3, "camera": {"eye": [60, -30, 40]}})
            h = await frame_of(ws, 3)
            assert h["kind"] == "full"
            await ws.close()
            await s.close()
        asyncio.run(run())
    finally:
        v.close()
    log = v.proc.stderr.read()
    assert "view 2" in log and "lights[0].intensity" in log, log


def test_several_volumes_take_the_page_s_modes_and_crop_and_render_with_passes(tmp_path):
    scene = {"volumes": [{"volume": {"generator": "marschner-lobb", "dims": [24, 24, 24]}},
                         {"volume": {"generator": "gaussian", "dims": [16, 16, 16], "origin": [5, 5, 5]}}]}
    path = write_scene(tmp_path, "two.json", scene)
    v = Viewer([path, "--passes", "3"], str(tmp_path))
    try:
        async def run():
            s, ws, hello = await session(v)
            # -> nothing locked or refused: several volumes take every mode the page offers
            # (docs/model.md section 14)
            assert "mode" not in hello["locked"], hello["locked"]
            assert "mode" not in hello.get("refused", {}), hello["refused"]
            await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32], "render": {"mode": "mip"}})
            h = await frame_of(ws, 1)
            while h["kind"] != "full":
                h = await frame_of(ws, 1)
            # (the crop box cuts every volume; jittered passes refine the composite frame)
            await ws.send_json({"type": "state", "seq": 2, "viewport": [32, 32],
                                "render": {"mode": "composite", "crop": {"min": [0, 0, 0], "max": [9, 9, 9]}}})
            h = await frame_of(ws, 2)
            assert h["kind"] == "full" and not h["converged"], h
            await ws.close()
            await s.close()
        asyncio.run(run())
    finally:
        v.close()


def test_the_page_leaves_every_control_to_several_volumes(browser, tmp_path):
    scene = {"volumes": [{"volume": {"generator": "marschner-lobb", "dims": [24, 24, 24]}},
                         {"volume": {"generator": "gaussian", "dims": [16, 16, 16], "origin": [5, 5, 5]}}]}
    v = Viewer([write_scene(tmp_path, "two.json", scene), "--passes", "0"], str(tmp_path))
    try:
        browser.get(v.url + "&size=64")
        s = wait_for(lambda: (lambda s: s if s and s["converged"] else None)(browser.execute_script(
            "return window.volcastStats")), 120, "the page's converged frame")
        assert s["errors"] == []
        # -> mode, iso value, step and the crop box all change (docs/model.md section 14)
        for id in ("mode", "iso", "step", "crop-on", "crop-invert"):
            assert not browser.find_element("id", id).get_property("disabled"), id
    finally:
        v.close()


# --- 2: idle connections ---------------------------------------------------------------------

def raw_get(base, path, host=None, timeout=30):
    parts = urllib.parse.urlsplit(base)
    c = http.client.HTTPConnection(parts.hostname, parts.port, timeout=timeout)
    c.putrequest("GET", path, skip_host=True)
    c.putheader("Host", parts.netloc if host is None else host)
    c.endheaders()
    r = c.getresponse()
    body = r.read()
    c.close()
    return r.status, body


def closed_by_server(sock, timeout=30):
    """True when the server closes `sock` (EOF or reset) within `timeout` seconds"""
    sock.settimeout(timeout)
    try:
        return sock.recv(4096) == b""
    except ConnectionResetError:
        return True
    except socket.timeout:
        return False


def test_idle_connections_beyond_the_cap_close_and_the_page_is_still_served(ml_scene):
    v = Viewer([ml_scene, "--passes", "0", "--max-connections", "8", "--idle-timeout", "1"], os.path.dirname(ml_scene))
    parts = urllib.parse.urlsplit(v.base)
    idle = []
    try:
        # 40 connections that send nothing, and 5 that send half a request's headers
        for i in range(45):
            sock = socket.create_connection((parts.hostname, parts.port), timeout=10)
            if i >= 40:
                sock.sendall(b"GET / HTTP/1.1\r\nHost: " + parts.netloc.encode() + b"\r\n")
            idle.append(sock)
        # -> an authorised client gets the page and a WebSocket
        assert raw_get(v.base, urllib.parse.urlsplit(v.url).path + "?token=" + v.token)[0] == 200

        assert_a_frame_renders(v)
        # -> and every idle connection is closed by the server (beyond the cap, or idle 1 s)
        assert all(closed_by_server(sock) for sock in idle)
        # (an idle connection left alone closes too)
        late = socket.create_connection((parts.hostname, parts.port), timeout=10)
        assert closed_by_server(late)
        idle.append(late)
    finally:
        for sock in idle:
            sock.close()
        v.close()
    log = v.proc.stderr.read()
    assert len(log) < 5000, log[-2000:]


def test_holding_more_connections_than_the_file_limit_leaves_the_page_served_and_the_log_short(ml_scene):
    # The attack with 1100 connections at a file limit of 1024, scaled down: a limit of 200
    # file descriptors and 300 connections held open
    def limit():
        resource.setrlimit(resource.RLIMIT_NOFILE, (200, 200))
    v = Viewer([ml_scene, "--passes", "0", "--max-connections", "1000", "--idle-timeout", "2"], os.path.dirname(ml_scene),
               preexec_fn=limit)
    parts = urllib.parse.urlsplit(v.base)
    held = []
    try:
        for _ in range(300):
            held.append(socket.create_connection((parts.hostname, parts.port), timeout=10))
        # -> the page is served (the cap keeps file descriptors for the server's own work)
        assert raw_get(v.base, "/?token=" + v.token)[0] == 200
        assert raw_get(v.base, "/static/viewer.js?token=" + v.token)[0] == 200
    finally:
        for sock in held:
            sock.close()
        v.close()
    log = v.proc.stderr.read()
    assert len(log) < 5000 and "Too many open files" not in log, log[-2000:]


def test_a_flood_of_log_lines_is_a_few_lines():
    import volcast_view_guard as guard
    out = io.StringIO()
    log = guard.RateLimitedLog(period=0.2, burst=3, stream=out)
    for i in range(100000):
        log(f"volcast view: socket.accept() out of system resource {i}")
    # -> the first 3 lines of the period, then (next period) one line counting the others
    assert out.getvalue().count("\n") == 3
    time.sleep(0.3)
    log("volcast view: the next period")
    lines = out.getvalue().splitlines()
    assert len(lines) == 5 and lines[3] == "volcast view: (99997 more such lines left out)", lines


# --- 3 and 8: the browser ------------------------------------------------------------------

@pytest.fixture(scope="module")
def opened(tmp_path_factory, ml_scene):
    """A viewer that starts a BROWSER stub: it records its arguments and its pid, then stays
    in the foreground (sleeps) as a browser without a remote would"""
    d = tmp_path_factory.mktemp("browser")
    stub = d / "browser.sh"
    stub.write_text(f'#!/bin/sh\necho $$ > {d}/pid\nprintf "%s\\n" "$@" > {d}/argv.tmp\nmv {d}/argv.tmp {d}/argv\n'
                    "exec sleep 600\n")
    stub.chmod(0o700)
    env = dict(os.environ, BROWSER=str(stub))
    v = Viewer([ml_scene, "--passes", "0"], os.path.dirname(ml_scene), open_browser=True, env=env)
    wait_for(lambda: (d / "argv").exists(), 60, "the browser stub's start")
    yield v, d
    v.close()
    try:
        os.kill(int((d / "pid").read_text()), signal.SIGTERM)
    except (OSError, ValueError):
        pass


def test_the_browser_is_started_without_the_token_on_its_command_line(opened):
    v, d = opened
    argv = (d / "argv").read_text().splitlines()
    pid = int((d / "pid").read_text())
    # -> neither the recorded arguments nor the running command line (what ps shows) hold it
    assert v.token not in " ".join(argv)
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        assert v.token.encode() not in f.read()
    # -> the argument is a file of this user's alone that sends the browser to the page
    assert len(argv) == 1 and argv[0].startswith("file://"), argv
    path = argv[0][len("file://"):]
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(os.path.dirname(path)).st_mode) == 0o700
    text = open(path).read()
    assert v.url in text and 'http-equiv="refresh"' in text
    # -> and the page it names works
    assert status(v.url) == 200


def test_the_file_the_browser_is_given_opens_the_page(opened, browser):
    v, d = opened
    browser.get((d / "argv").read_text().strip())
    # -> the browser is sent on to the viewer's page, which connects and draws a frame
    wait_for(lambda: browser.current_url.startswith(v.base + "/?token="), 60, "the page's URL")
    wait_for(lambda: (browser.execute_script("return window.volcastStats") or {}).get("frames", 0) > 0, 120,
             "a frame on the page")


def test_a_browser_command_that_stays_in_the_foreground_does_not_hold_the_server(opened):
    v, d = opened
    pid = int((d / "pid").read_text())
    os.kill(pid, 0)  # (the stub is still running: the viewer's call of it has not returned)
    assert status(v.url) == 200

    assert_a_frame_renders(v)
    os.kill(pid, 0)


# --- 4: Host and Origin --------------------------------------------------------------------

def test_another_host_header_gets_403(viewer):
    port = urllib.parse.urlsplit(viewer.base).port
    path = "/?token=" + viewer.token
    # -> the server's own address, and localhost, at its port
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"LOCALHOST:{port}"):
        assert raw_get(viewer.base, path, host)[0] == 200, host
    # -> a DNS-rebinding page's name, another port, none
    for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1:{port + 1}", f"localhost.evil.example:{port}", ""):
        code, body = raw_get(viewer.base, path, host)
        assert code == 403 and b"Host" in body, (host, code)


def test_a_websocket_from_another_origin_gets_403(viewer):
    async def connect(origin):
        async with aiohttp.ClientSession() as s:
            try:
                async with s.ws_connect(f"{viewer.base}/ws?token={viewer.token}", origin=origin) as ws:
                    return json.loads((await receive(ws, 60)).data)["type"]
            except aiohttp.WSServerHandshakeError as e:
                return e.status

    async def run():
        # -> the page's own origin: served
        assert await connect(viewer.base) == "hello"
        assert await connect(viewer.base.replace("127.0.0.1", "localhost")) == "hello"
        # -> another site's page, a file's ("null"), another port: 403
        port = urllib.parse.urlsplit(viewer.base).port
        for origin in ("http://evil.example", "null", f"http://127.0.0.1:{port + 1}", f"https://127.0.0.1:{port}"):
            assert await connect(origin) == 403, origin
    asyncio.run(run())


# --- 5: sessions and their size ------------------------------------------------------------

def test_sessions_and_view_sizes_are_capped(ml_scene):
    v = Viewer([ml_scene, "--passes", "0", "--max-sessions", "2", "--max-pixels", "65536"], os.path.dirname(ml_scene))
    try:
        async def run():
            s1, ws1, _ = await session(v)
            s2, ws2, _ = await session(v)
            # -> a third page: an error naming the cap, and the connection closed
            s3 = aiohttp.ClientSession()
            ws3 = await s3.ws_connect(f"{v.base}/ws?token={v.token}")
            m = json.loads((await receive(ws3, 60)).data)
            assert m["type"] == "error" and "at most 2 pages" in m["message"] and "--max-sessions" in m["message"], m
            assert (await receive(ws3, 60)).type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED)
            await s3.close()
            # -> a view of more pixels than the cap: an error naming it; one within renders
            await ws1.send_json({"type": "state", "seq": 1, "viewport": [512, 512]})
            m = await reply(ws1)
            assert m["type"] == "error" and "65536" in m["message"] and "--max-pixels" in m["message"], m
            await ws1.send_json({"type": "state", "seq": 2, "viewport": [256, 256]})
            assert (await frame_of(ws1, 2))["width"] == 256
            # -> a page closed makes room for another
            await ws2.close()
            await s2.close()
            s4, ws4, hello = await session(v)
            assert hello["max_pixels"] == 65536
            for ws, s in ((ws1, s1), (ws4, s4)):
                await ws.close()
                await s.close()
        asyncio.run(run())
    finally:
        v.close()


# --- 6: a long frame superseded, and at shutdown ------------------------------------------

# A frame that would take minutes: 2048^2 rays from inside the box (every one through it)
# through every sample of an all-faintly-opaque transfer function (nothing to skip, no early
# termination) at a step of 0.002 voxels
SLOW = {"viewport": [2048, 2048], "camera": {"eye": [19.5, 19.5, 5], "center": [19.5, 19.5, 19.5], "up": [0, 1, 0]},
        "render": {"step": 2e-3, "early_termination": 1.0},
        "transfer": {"points": [[-1, 1, 1, 1, 0.001], [2, 1, 1, 1, 0.001]]}}


def test_a_slow_frame_superseded_by_a_small_one_is_cancelled(ml_scene):
    v = Viewer([ml_scene, "--passes", "0"], os.path.dirname(ml_scene))
    try:
        async def run():
            s, ws, hello = await session(v)
            # (a quick frame first: the renderer's last frame is 500 times cheaper a pixel)
            await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32]})
            assert (await next_frame(ws))["seq"] == 1
            await ws.send_json(dict({"type": "state", "seq": 2}, **SLOW))
            await asyncio.sleep(1.0)  # (its frame renders by now)
            await ws.send_json({"type": "state", "seq": 3, "viewport": [32, 32], "render": {"step": 1}})
            # -> the small frame comes (the slow one stopped); the slow one never
            h = await next_frame(ws, timeout=60)
            assert h["seq"] == 3 and h["width"] == 32, h
            await ws.close()
            await s.close()
        asyncio.run(run())
    finally:
        v.close()


def test_stopping_the_viewer_mid_frame_does_not_wait_for_the_frame(ml_scene):
    v = Viewer([ml_scene, "--passes", "0"], os.path.dirname(ml_scene))
    try:
        async def run():
            s, ws, hello = await session(v)
            await ws.send_json(dict({"type": "state", "seq": 1}, **SLOW))
            await asyncio.sleep(1.0)  # (its frame renders by now)
            v.proc.send_signal(signal.SIGINT)  # (Ctrl-C)
            # -> the viewer exits (the frame cancelled) and closes the connection
            v.proc.wait(60)
            await s.close()
        asyncio.run(run())
        assert v.proc.returncode == 0
    finally:
        v.close()


# --- 7: volumes of extreme values ----------------------------------------------------------

@pytest.mark.parametrize("name, voxels", [
    ("constant-1e16", np.full((6, 6, 6), 1e16, np.float32)),
    ("near-flt-max", np.linspace(0, 3e38, 216, dtype=np.float32).reshape(6, 6, 6)),
    ("flt-max-both-signs", np.linspace(-3.4e38, 3.4e38, 216, dtype=np.float32).reshape(6, 6, 6)),
])
def test_volumes_of_extreme_values_start_the_viewer(tmp_path, name, voxels):
    path = str(tmp_path / f"{name}.nrrd")
    volcast.write_volume(volcast.Volume(voxels), path)
    v = Viewer([path, "--passes", "0"], str(tmp_path))
    try:
        async def run():
            s, ws, hello = await session(v)
            # -> the histogram counts every voxel, a constant volume's all in one bin
            assert sum(hello["histogram"]) == voxels.size
            if name.startswith("constant"):
                assert hello["histogram"][0] == voxels.size
            else:  # (spread evenly over the range: 216 voxels in 128 bins, 1 or 2 a bin)
                assert min(hello["histogram"]) >= 1 and max(hello["histogram"]) <= 3
            # -> a view is rendered, or (a range float cannot hold) answered with the reason
            await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32]})
            while True:
                m = await receive(ws, 120)
                if m.type == aiohttp.WSMsgType.BINARY:  # (the scalar renderer computes in double)
                    assert name != "flt-max-both-signs" or hello["device"] == "scalar"
                    break
                msg = json.loads(m.data)
                # (the default ramp spans the 2nd to the 99.8th percentile: about 6.6e38, beyond float)
                assert msg["type"] == "error" and name == "flt-max-both-signs" and \
                    "is beyond float's largest value" in msg["message"], msg
                break
            await ws.close()
            await s.close()
        asyncio.run(run())
    finally:
        v.close()
