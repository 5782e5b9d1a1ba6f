"""volcast view's server without a browser (engine/python/volcast_view.py): the token, bad
messages answered and changing nothing (a colour map's among them), a client leaving
mid-frame, newest-wins frames, and the CLI's own errors. The page's side is tests/browser/test_view_browser.py.
"""
import asyncio
import json
import os
import struct
import subprocess
import urllib.error
import urllib.request

import numpy as np
import pytest

from conftest import CLI, Viewer

import volcast

if os.environ.get("CI"):
    import aiohttp  # (CI installs it: its absence is a failure there)
else:
    aiohttp = pytest.importorskip("aiohttp")


def status(url):
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            return r.status
    except urllib.error.HTTPError as e:
        return e.code


def test_requests_without_the_token_get_403(viewer):
    assert status(viewer.url) == 200
    for path in ("/", "/?token=wrong", "/static/viewer.js", "/static/viewer.js?token=x" + viewer.token,
                 "/ws", "/scene.json?session=x", "/frame.exr", f"/?token={viewer.token[:-1]}"):
        assert status(viewer.base + path) == 403, path
    assert status(f"{viewer.base}/static/viewer.js?token={viewer.token}") == 200
    # (a session that does not exist: 404, not another page's scene)
    assert status(f"{viewer.base}/scene.json?token={viewer.token}&session=0123") == 404


def frame_header(data):
    n = struct.unpack(">I", data[:4])[0]
    return json.loads(data[4:4 + n])


async def session(viewer):
    s = aiohttp.ClientSession()
    ws = await s.ws_connect(f"{viewer.base}/ws?token={viewer.token}")
    hello = await ws.receive_json(timeout=300)
    assert hello["type"] == "hello"
    return s, ws, hello


async def next_text(ws, timeout=60):
    """The next JSON message, passing over frames: an earlier state's refining passes may
    arrive before the answer to a later message."""
    while True:
        m = await ws.receive(timeout=timeout)
        if m.type == aiohttp.WSMsgType.TEXT:
            return json.loads(m.data)
        assert m.type == aiohttp.WSMsgType.BINARY, m


async def next_frame(ws, timeout=300):
    while True:
        m = await ws.receive(timeout=timeout)
        if m.type == aiohttp.WSMsgType.BINARY:
            return frame_header(m.data)
        if m.type == aiohttp.WSMsgType.TEXT:
            msg = json.loads(m.data)
            assert msg["type"] != "error", msg


async def release_after_a_draft(ws, release):
    """After a burst of dragging states: the frames until a draft comes, then `release` sent and
    the frames until its converged one. (The release waits for a draft: a busy server may read
    the whole burst, and a release with it, before it renders any, and then renders the release
    alone.)"""
    seen = []
    while not any(h["kind"] == "draft" for h in seen):
        seen.append(await next_frame(ws))
    await ws.send_json(release)
    while True:
        h = await next_frame(ws)
        seen.append(h)
        if h["seq"] == release["seq"] and h["converged"]:
            return seen


def saved_scene(viewer, sid):
    with urllib.request.urlopen(f"{viewer.base}/scene.json?token={viewer.token}&session={sid}", timeout=60) as r:
        return json.load(r)


def test_bad_messages_are_answered_and_change_nothing(viewer):
    async def run():
        s, ws, hello = await session(viewer)
        good = {"type": "state", "seq": 1, "viewport": [64, 48], "camera": {"eye": [90, -40, 70]}}
        await ws.send_json(good)
        assert (await next_frame(ws))["seq"] == 1

        def view():  # (the saved scene but its passes: seq 1 may still be refining)
            saved = saved_scene(viewer, hello["session"])
            saved["render"].pop("passes")
            return saved
        before = view()
        bad = [
            "not json",
            "[1, 2]",
            json.dumps({"type": "delete"}),
            json.dumps({"type": "state", "camera": {"eye": [0, 0, "x"]}}),
            '{"type": "state", "camera": {"eye": [0, 0, 1e999]}}',
            '{"type": "state", "camera": {"eye": [0, 0, NaN]}}',
            json.dumps({"type": "state", "camera": {"eye": before["camera"]["center"]}}),  # eye at the centre
            json.dumps({"type": "state", "viewport": [100000, 10]}),
            json.dumps({"type": "state", "render": {"step": -1}}),
            json.dumps({"type": "state", "render": {"max_device_bytes": 10}}),
            json.dumps({"type": "state", "transfer": {"points": [[0, 1, 1, 1]]}}),
            json.dumps({"type": "state", "transfer": {"preset": "no-such-preset"}}),
            # the server never reads a path the page sends
            json.dumps({"type": "state", "volume": {"file": "/etc/passwd"}}),
            json.dumps({"type": "state", "render": {"step": 2}, "camera": {"fov_y": 500}}),  # one bad part: none applies
            json.dumps({"type": "state", "quality": "best"}),
            json.dumps({"type": "state", "lights": "sun"}),
            json.dumps({"type": "state", "lights": "headlight", "camera": {"eye": [1, 2]}}),  # none applies
        ]
        for text in bad:
            await ws.send_str(text)
            m = await next_text(ws)
            assert m["type"] == "error" and m["message"], text
        await ws.send_bytes(b"\x00\x01")
        assert (await next_text(ws))["type"] == "error"
        assert view() == before
        # and the connection still serves (the frames of seq 1's refining passes passed over)
        await ws.send_json(dict(good, seq=2, camera={"eye": [80, -60, 60]}))
        while (await next_frame(ws))["seq"] != 2:
            pass
        assert saved_scene(viewer, hello["session"])["camera"]["eye"] == [80, -60, 60]
        await ws.close()
        await s.close()
    asyncio.run(run())


def test_a_client_leaving_mid_frame_leaves_the_server_serving_others(viewer):
    async def run():
        s1, ws1, _ = await session(viewer)
        await ws1.send_json({"type": "state", "seq": 1, "viewport": [400, 400]})
        await asyncio.sleep(0.05)
        await ws1.close()  # (while its frame renders)
        await s1.close()
        s2, ws2, _ = await session(viewer)
        await ws2.send_json({"type": "state", "seq": 7, "viewport": [64, 64]})
        h = await next_frame(ws2)
        assert h["seq"] == 7 and h["width"] == 64
        await ws2.close()
        await s2.close()
    asyncio.run(run())


def test_newest_wins_drafts_while_dragging_then_the_full_frame_and_passes(viewer):
    async def run():
        s, ws, hello = await session(viewer)
        # A burst of views while "dragging": the frames that arrive are drafts at half size,
        # fewer than the views (the ones overtaken are dropped), the last of the newest view
        eye = [90.0, -40.0, 70.0]
        for i in range(30):
            eye[0] -= 1
            await ws.send_json({"type": "state", "seq": i, "interacting": True, "viewport": [128, 96],
                                "camera": {"eye": eye}})
        seen = await release_after_a_draft(ws, {"type": "state", "seq": 100, "interacting": False, "viewport": [128, 96]})
        drafts = [h for h in seen if h["kind"] == "draft"]
        # (reduced: half the size a side first, then what the draft time aims at)
        assert drafts and drafts[0]["width"] == 64 and drafts[0]["height"] == 48
        assert all(16 <= h["width"] <= 128 and abs(h["width"] / h["height"] - 4 / 3) < 0.1 for h in drafts)
        assert len(drafts) < 30
        final = [h for h in seen if h["seq"] == 100]
        assert final[0]["kind"] == "full" and final[0]["width"] == 128
        assert [h["pass"] for h in final[1:]] == list(range(1, len(final)))
        assert all(h["kind"] == "refine" for h in final[1:]) and len(final) <= 1 + 3
        await ws.close()
        await s.close()
    asyncio.run(run())


def test_the_cli_refuses_bad_arguments(tmp_path):
    for args, text in [(["--port", "70000"], "--port"), (["--passes", "-1"], "--passes"), (["--draft-ms", "0"], "--draft-ms"),
                       ([str(tmp_path / "missing.json")], "does not exist")]:
        r = subprocess.run([CLI, "view", "--no-open", *args], capture_output=True, text=True, timeout=60)
        assert r.returncode != 0 and text in r.stderr, (args, r.stderr)
    bad = tmp_path / "bad.json"
    bad.write_text('{"camera": {"fov_y": 500}}')
    r = subprocess.run([CLI, "view", "--no-open", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "camera.fov_y" in r.stderr and not r.stdout


def test_another_host_is_served_only_when_asked_with_a_warning(ml_scene):
    v = Viewer([ml_scene, "--host", "0.0.0.0", "--passes", "0"], os.path.dirname(ml_scene))
    try:
        assert "0.0.0.0" in v.url
        assert status(v.url) == 200
    finally:
        v.close()
    assert "warning: listening on 0.0.0.0" in v.proc.stderr.read()


def test_a_quality_preset_sets_the_step_and_the_scene_s_own_comes_back(viewer):
    async def run():
        s, ws, hello = await session(viewer)
        own = saved_scene(viewer, hello["session"])["render"]
        for quality, step, termination in [("reference", 0.125, 1.0), ("draft", 1.0, 0.99),
                                            ("scene", own["step"], own["early_termination"])]:
            await ws.send_json({"type": "state", "quality": quality, "viewport": [32, 32]})
            while True:  # (the reply comes before the frames)
                m = await ws.receive(timeout=300)
                if m.type == aiohttp.WSMsgType.TEXT:
                    break
            reply = json.loads(m.data)
            assert reply["type"] == "render" and reply["render"]["step"] == step, (quality, reply)
            saved = saved_scene(viewer, hello["session"])["render"]
            assert saved["step"] == step and saved["early_termination"] == termination, quality
        await ws.close()
        await s.close()
    asyncio.run(run())


def test_a_colour_map_message_is_checked_and_takes_the_scenes_opacity(viewer, ml_scene):
    async def run():
        s, ws, hello = await session(viewer)
        assert hello["colormaps"] == ["grey", "bone", "hot", "viridis", "inferno", "cool-warm"]  # (the ramps)
        assert set(hello["views"]) == {"anterior", "posterior", "left", "right", "superior", "inferior"}
        assert hello["patient"]["frame"] == ""  # (a generator: the grid's axes taken as RAS)
        await ws.send_json({"type": "state", "seq": 1, "viewport": [32, 32]})
        assert (await next_frame(ws))["seq"] == 1
        def view():  # (the saved scene but its passes, still refining)
            saved = saved_scene(viewer, hello["session"])
            saved["render"].pop("passes")
            return saved
        before = view()
        bad = [({"colormap": "viridis"}, "colormap: expected an object"),
               ({"colormap": {"name": "labels"}}, "colormap.name: expected one of grey, bone"),
               ({"colormap": {"name": "viridis", "window": 0}}, "colormap.window: expected a number > 0"),
               ({"colormap": {"name": "viridis", "window": True}}, "colormap.window: expected a number > 0"),
               ({"colormap": {"name": "viridis", "level": "1"}}, "colormap.level: expected a finite number"),
               ({"colormap": {"name": "viridis", "gamma": 2}}, "colormap: unknown key 'gamma'")]
        for part, expected in bad:
            await ws.send_json(dict(part, type="state"))
            m = await next_text(ws)
            assert m["type"] == "error" and m["message"].startswith(expected), (part, m)
        await ws.send_str('{"type": "state", "colormap": {"name": "viridis", "level": NaN}}')
        m = await next_text(ws)
        assert m["type"] == "error" and m["message"].startswith("colormap.level: expected a finite number"), m
        assert view() == before
        # -> good ones: the points of volcast.colormap_transfer over level -+ window / 2, the
        # opacity the scene's control points' each time (not the last map's: its points are not kept)
        scene = volcast.load_scene(ml_scene)
        for window, level in ((0.4, 0.5), (0.2, 0.55)):
            expected = volcast.colormap_transfer("hot", level - window / 2, level + window / 2, scene.transfer)
            await ws.send_json({"type": "state", "colormap": {"name": "hot", "window": window, "level": level}})
            m = await next_text(ws)
            assert m["type"] == "transfer", m
            assert np.array(m["points"]) == pytest.approx(np.array(expected.control_points))
            assert np.array(view()["transfer"]["points"]) == pytest.approx(np.array(expected.control_points))
        await ws.close()
        await s.close()
    asyncio.run(run())
