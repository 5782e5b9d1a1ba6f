"""volcast view: explore a volume in the browser, rendered by volcast (README, "volcast view").

    python3 -m volcast_view [SCENE.json | VOLUME] [--port N] [--host H] [--no-open]

(`volcast view ...` runs this.) A local aiohttp server renders with the volcast module and
streams the frames to the page over a WebSocket; the page sends the view (camera, transfer
function, settings) as JSON messages. The first line of standard output is the page's URL,
with a token made for this run: every request without it is answered 403.

Frames, per connection (each browser tab has its own view):
- while the user drags: the draft (docs/model.md's draft preset: step one voxel, trilinear,
  early termination 0.99) at a reduced size, which follows the drafts' render times so that
  one takes about 60 ms (--draft-ms; half the size a side to start, between 1/8 and 1), as
  ParaView's and VTK's interactive subsampling do;
- when they stop: the full size at the scene's own settings (the "full-quality frame",
  what `volcast render` of the saved scene gives), then jittered passes (docs/model.md 4,
  quadrature "jittered", seeds 1, 2, ...) averaged with it until the mean changes by less
  than 1e-3 on every channel, 16 passes (--passes), or the next interaction;
- newest wins: a frame of a view that has changed since is dropped, and a connection holds
  at most one frame waiting to be sent (a newer one replaces it, never queues behind it).

The server never reads a path the page sends: the messages carry numbers and names only,
each checked by volcast's own validation on a copy of the view, and by what the renderers
would refuse when the frame starts (volcast_view_checks), which a bad message leaves as it
was (the page gets {"type": "error", "message": ...}); a frame that fails all the same is
answered and logged, the view goes back to the last one that rendered, and the page's
session goes on. A newer view stops the frame in progress (between bands of rows).

Limits (volcast_view_guard): the Host must be this server's address (or localhost) and a
WebSocket's Origin its page, else 403; at most --max-connections connections, one idle
(no request in progress) for --idle-timeout seconds closed; at most --max-sessions pages
and --max-pixels pixels a view; errors logged a few lines a period. The browser opens a
file of this user's alone that sends it to the URL, so the token is on no command line.
"""

import argparse
import asyncio
import concurrent.futures
import ipaddress
import json
import logging
import math
import os
import secrets
import signal
import struct
import sys
import tempfile
import time

import numpy as np
from aiohttp import WSMsgType, web

import volcast
import volcast_view_guard as guard
from volcast_view_checks import BadMessage, box_of, check_view, locked_keys
from volcast_view_source import Source, encode

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "volcast_view_static")
MAX_MESSAGE = 1 << 20          # bytes of one message from the page
MAX_SIDE = 4096                # pixels of the viewport a side
MAX_PIXELS = 2048 * 2048       # pixels of a view (--max-pixels): a session holds about 100 bytes a pixel
MAX_SESSIONS = 8               # pages (tabs) served at once (--max-sessions)
DRAFT_MS = 60.0                # the drafts' render time aimed at (--draft-ms): their size follows it
DRAFT_SCALES = (0.125, 1.0)    # the draft's size against the viewport's, a side: at least, at most
PASSES = 16                    # jittered passes after the full frame (--passes)
CONVERGED = 1e-3               # the mean's largest change a pass, on any channel
RENDER_KEYS = {"step", "mode", "iso_value", "interpolation", "clip_planes", "crop", "shading",
               "early_termination", "background"}
CAMERA_KEYS = {"eye", "center", "up", "fov_y", "view_height", "projection"}
MESSAGE_KEYS = {"type", "seq", "interacting", "viewport", "camera", "transfer", "render", "quality"}
QUALITIES = ("scene", "draft", "interactive", "reference")  # "scene": the scene's own as loaded
QUALITY_KEYS = ("step", "interpolation", "early_termination", "quadrature")  # what a preset sets


class Superseded(Exception):
    """Raised from a frame's progress callback: its view has changed (or the server stops)"""


def is_finite_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def finite_vector(v, what):
    if not (isinstance(v, list) and len(v) == 3 and all(is_finite_number(x) for x in v)):
        raise BadMessage(f"{what}: expected [x, y, z], three finite numbers, got {json.dumps(v)[:80]}")
    return [float(x) for x in v]


def object_of(value, allowed, what):
    """`value`, a JSON object with some of the keys `allowed`, or BadMessage naming `what`"""
    if not isinstance(value, dict):
        raise BadMessage(f"{what}: expected an object")
    unknown = set(value) - allowed
    if unknown:
        raise BadMessage(f"{what}: unknown key {sorted(unknown)[0]!r}, expected some of: {', '.join(sorted(allowed))}")
    return value


class Server:
    def __init__(self, source, backend, passes=PASSES, draft_ms=DRAFT_MS, max_sessions=MAX_SESSIONS,
                 max_pixels=MAX_PIXELS):
        self.source = source
        self.passes = passes
        self.draft_ms = draft_ms
        self.max_sessions = max_sessions
        self.max_pixels = max_pixels
        self.renderer = volcast.Renderer(backend)
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)  # one device, one frame at a time
        self.token = secrets.token_urlsafe(24)
        self.sessions = {}
        self.device = self.renderer.name
        # (the OpenCL kernel computes in float; the scalar renderer as the scene's precision says)
        self.float_renderer = self.renderer.name != "scalar"
        self.log = guard.RateLimitedLog()
        self.hosts = None        # the Host headers answered (guard.Hosts), once the port is known
        self.connections = None  # the guard.ConnectionGuard
        self.closing = False
        self.last_cost = None    # segments a ray could take, in the last frame rendered

    def render_and_encode(self, scene, draft, mean=None, stop=None):
        """In the render thread: the frame (or, with `mean`, the mean it updates), encoded;
        Superseded as soon as `stop()` (or shutdown) says (the progress callback runs between
        bands of rows and stops this frame alone)"""
        def progress(_):
            if self.closing or (stop is not None and stop()):
                raise Superseded()
        if self.closing:
            raise Superseded()
        # A frame stops only between bands of rows, and the OpenCL renderer sizes a frame's
        # first band from the last frame's time a pixel: a frame 1000 times costlier a pixel
        # than the last (a step 1000 times finer) would take minutes to stop. A first frame, or
        # one over 4 times costlier, comes after a 16x16 frame of its view, which sets the rate
        cost = math.dist(*box_of(scene.volume)) / json.loads(scene.state_json())["render"]["step"]
        if self.last_cost is None or cost > 4 * self.last_cost:
            probe = scene.copy()
            cam = probe.camera
            cam.width = cam.height = 16
            probe.camera = cam
            self.renderer.render(probe, progress)
        self.last_cost = cost
        start = time.perf_counter()
        rgba = self.renderer.render(scene, progress)
        ms = 1000.0 * (time.perf_counter() - start)
        stats = dict(self.renderer.last_stats)
        shown = rgba if mean is None else mean(rgba)
        fmt, data = encode(shown, draft)
        return rgba, ms, stats, fmt, data

    async def run(self, fn, *args):
        return await asyncio.get_running_loop().run_in_executor(self.pool, fn, *args)

    def shutdown(self):
        """Stops the frame in flight (and any queued) so that exiting does not wait for it"""
        self.closing = True
        self.renderer.cancel()
        self.pool.shutdown(wait=False, cancel_futures=True)


class Session:
    """One page's view and its frames"""

    def __init__(self, server, ws):
        self.server = server
        self.ws = ws
        self.id = secrets.token_hex(8)
        self.scene = server.source.scene.copy()
        self.version = 0
        self.seq = 0
        self.interacting = False
        self.wake = asyncio.Event()
        self.outbox = None
        self.out_ready = asyncio.Event()
        self.full = None       # the full-quality frame of the current view (RGBA float32)
        self.shown = None      # what the page shows at full size: the mean of the passes
        self.good = self.scene  # the last view a frame rendered (a frame that fails goes back to it)
        self.draft_scale = 0.5

    def hello(self):
        s = self.server.source
        state = json.loads(self.scene.state_json())
        sp = self.scene.volume.spacing
        return {
            "type": "hello", "session": self.id, "name": s.name, "device": self.server.device,
            "dims": list(self.scene.volume.dims), "range": list(s.range), "histogram": s.histogram,
            "finest_spacing": float(min(sp)), "editable": s.editable, "max_pixels": self.server.max_pixels,
            "locked": locked_keys(self.scene),
            "transfer": {"kind": self.scene.transfer.kind,
                         "points": [list(p) for p in self.scene.transfer.control_points]},
            "presets": [p["name"] for p in volcast.transfer_presets()],
            "camera": state["camera"], "render": state["render"],
            "box": [list(self.scene.volume.origin),
                    [o + (n - 1) * d for o, n, d in zip(self.scene.volume.origin, self.scene.volume.dims, sp)]],
        }

    def apply(self, msg):
        """The view after `msg`, on a copy: raises BadMessage (or volcast's error) and leaves
        the view as it was when any part is wrong"""
        object_of(msg, MESSAGE_KEYS, "the message")
        trial = self.scene.copy()
        if "viewport" in msg:
            v = msg["viewport"]
            if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, int) and not isinstance(x, bool)
                                                                 and 16 <= x <= MAX_SIDE for x in v)):
                raise BadMessage(f"viewport: expected [width, height], integers in [16, {MAX_SIDE}], got {json.dumps(v)[:80]}")
            if v[0] * v[1] > self.server.max_pixels:
                raise BadMessage(f"viewport: {v[0]}x{v[1]} is {v[0] * v[1]} pixels, more than the {self.server.max_pixels} "
                                 "a view may have (volcast view --max-pixels): expected a smaller view")
            cam = trial.camera
            cam.width, cam.height = v
            trial.camera = cam
        if "camera" in msg:
            c = object_of(msg["camera"], CAMERA_KEYS, "camera")
            cam = trial.camera
            for key in ("eye", "center", "up"):
                if key in c:
                    setattr(cam, key, finite_vector(c[key], f"camera.{key}"))
            for key in ("fov_y", "view_height"):
                if key in c:
                    if not is_finite_number(c[key]):
                        raise BadMessage(f"camera.{key}: expected a finite number")
                    setattr(cam, key, float(c[key]))
            if "projection" in c:
                if c["projection"] not in ("perspective", "orthographic"):
                    raise BadMessage("camera.projection: expected 'perspective' or 'orthographic'")
                cam.projection = c["projection"]
            cam.validate()
            trial.camera = cam
        if "transfer" in msg:
            t = msg["transfer"]
            if not isinstance(t, dict) or len(t) != 1 or not ({"points", "preset"} & set(t)):
                raise BadMessage("transfer: expected {\"points\": [[value, r, g, b, a], ...]} or {\"preset\": name}")
            if not self.server.source.editable:
                raise BadMessage("transfer: this scene's transfer functions (by label, or of several volumes) are not "
                                 "edited here")
            unit = trial.transfer.opacity_unit_distance
            if "points" in t:
                pts = t["points"]
                if not (isinstance(pts, list) and 1 <= len(pts) <= 256 and all(
                        isinstance(p, list) and len(p) == 5 and all(is_finite_number(x) for x in p) for p in pts)):
                    raise BadMessage("transfer.points: expected 1 to 256 points [value, r, g, b, a] of finite numbers")
                trial.transfer = volcast.TransferFunction.points([tuple(float(x) for x in p) for p in pts], unit)
            else:
                if not isinstance(t["preset"], str):
                    raise BadMessage("transfer.preset: expected a preset's name")
                trial.transfer = volcast.preset_transfer(t["preset"], trial.volume, unit)
        if "quality" in msg:
            q = msg["quality"]
            if q not in QUALITIES:
                raise BadMessage(f"quality: expected one of {', '.join(QUALITIES)}, got {json.dumps(q)[:40]}")
            if q == "scene":
                own = json.loads(self.server.source.scene.state_json())["render"]
                trial.set(**{k: own[k] for k in QUALITY_KEYS})
            else:
                trial.apply_quality(q)
        if "render" in msg:
            r = object_of(msg["render"], RENDER_KEYS, "render (the keys the viewer sets)")
            locked, current = locked_keys(trial), json.loads(trial.state_json())["render"]
            for key in sorted(k for k in set(r) & set(locked) if r[k] != current.get(k)):
                raise BadMessage(f"render.{key}: this scene's is fixed at {json.dumps(current.get(key))}: {locked[key]}")
            if r:
                trial.set(**r)
        if "interacting" in msg and not isinstance(msg["interacting"], bool):
            raise BadMessage("interacting: expected true or false")
        if "seq" in msg and not (isinstance(msg["seq"], int) and not isinstance(msg["seq"], bool)):
            raise BadMessage("seq: expected an integer")
        # What the renderers would refuse only when the frame starts
        check_view(trial, self.server.float_renderer or json.loads(trial.state_json())["render"]["precision"] == "float")
        self.scene = trial
        self.interacting = bool(msg.get("interacting", False))
        self.seq = msg.get("seq", self.seq)
        self.version += 1
        self.full = None
        self.wake.set()

    def draft_scene(self):
        s = self.scene.copy()
        cam = s.camera
        cam.width = max(16, round(cam.width * self.draft_scale))
        cam.height = max(16, round(cam.height * self.draft_scale))
        s.camera = cam
        # The draft preset, at the view's step where that is coarser
        step = json.loads(s.state_json())["render"]["step"]
        s.apply_quality("draft")
        if step > json.loads(s.state_json())["render"]["step"]:
            s.set(step=step)
        return s

    def post(self, header, data):
        """The newest frame for the sender; one not yet sent is dropped"""
        head = json.dumps(header).encode()
        self.outbox = struct.pack(">I", len(head)) + head + data
        self.out_ready.set()

    async def send_loop(self):
        while True:
            await self.out_ready.wait()
            self.out_ready.clear()
            message, self.outbox = self.outbox, None
            if message is not None:
                await self.ws.send_bytes(message)

    def header(self, kind, seq, ms, stats, fmt, width, height, k=0, converged=False):
        return {"type": "frame", "kind": kind, "seq": seq, "pass": k, "converged": converged, "format": fmt,
                "width": width, "height": height, "render_ms": round(ms, 2), "device": stats.get("device", self.server.device),
                "backend": stats.get("backend", "")}

    async def render_loop(self):
        """Renders the newest view, for ever: a frame that fails is answered with the error
        (and logged), the view goes back to the last one that rendered, and the loop goes on"""
        while True:
            await self.wake.wait()
            self.wake.clear()
            v, seq = self.version, self.seq
            try:
                await self.render_view(v, seq)
            except Superseded:
                pass  # the view changed while it rendered (or the server stops): the newer one renders
            except Exception as e:  # (volcast's errors, and any other: the session stays)
                if v != self.version or self.server.closing:
                    continue
                message = f"the frame of this view failed: {e}; the view is back to the last one that rendered"
                self.server.log(f"volcast view: session {self.id}: view {seq}: {type(e).__name__}: {e}")
                self.scene, self.full = self.good, None
                try:
                    await self.ws.send_json({"type": "error", "seq": seq, "message": message})
                except ConnectionError:
                    return

    async def render_view(self, v, seq):
        """The frames of view `v` (seq `seq`): a draft, or the full frame and its passes"""
        srv = self.server
        stop = lambda: v != self.version  # noqa: E731  (superseded: a newer view came)
        if self.interacting:
            # (a draft is finished and shown, superseded or not, so that a drag shows motion: its
            # size follows its render time, about --draft-ms; only shutdown stops it)
            s = self.draft_scene()
            _, ms, stats, fmt, data = await srv.run(srv.render_and_encode, s, True)
            self.good = self.scene if v == self.version else self.good
            self.post(self.header("draft", seq, ms, stats, fmt, s.camera.width, s.camera.height), data)
            # The next draft's size: render time goes with the pixels, so a side by the square
            # root of the time's ratio (halfway there, against noise)
            if ms > 0:
                aim = self.draft_scale * math.sqrt(srv.draft_ms / ms)
                self.draft_scale = min(DRAFT_SCALES[1], max(DRAFT_SCALES[0], math.sqrt(self.draft_scale * aim)))
            return
        s = self.scene.copy()
        rgba, ms, stats, fmt, data = await srv.run(srv.render_and_encode, s, False, None, stop)
        if v != self.version:
            return  # the view changed while it rendered: dropped, the newer one renders
        self.good = self.scene
        self.full = rgba
        self.shown = rgba.astype(np.float64)
        w, h = s.camera.width, s.camera.height
        # (several volumes take midpoint quadrature only: no jittered passes)
        passes = srv.passes if self.scene.volume_count == 1 else 0
        self.post(self.header("full", seq, ms, stats, fmt, w, h, 0, passes == 0), data)
        for k in range(1, passes + 1):
            if v != self.version:
                break
            j = self.scene.copy()
            j.set(quadrature="jittered", seed=k)
            change = [0.0]

            def update(rgba, n=k + 1):
                before = self.shown
                mean = before + (rgba.astype(np.float64) - before) / n
                change[0] = float(np.max(np.abs(mean - before)))
                self.shown = mean
                return mean.astype(np.float32)

            _, ms, stats, fmt, data = await srv.run(srv.render_and_encode, j, False, update, stop)
            if v != self.version:
                break
            converged = change[0] < CONVERGED or k == passes
            self.post(self.header("refine", seq, ms, stats, fmt, w, h, k, converged), data)
            if converged:
                break

    async def full_frame(self):
        """The full-quality frame of the current view (rendered now if not yet)"""
        if self.full is None:
            s = self.scene.copy()
            self.full, *_ = await self.server.run(self.server.render_and_encode, s, False)
        return self.full


def token_ok(request, server):
    given = request.query.get("token", "")
    return secrets.compare_digest(given.encode(), server.token.encode())


def make_app(server):
    @web.middleware
    async def guarded(request, handler):
        """Marks the connection busy while its request is served (guard.ConnectionGuard), and
        answers only this server's own Host (a DNS-rebinding page's name gets 403)"""
        if server.connections is not None:
            server.connections.request_started(request.protocol)
        try:
            if server.hosts is None or not server.hosts.allows(request.headers.get("Host", "")):
                expected = server.hosts.expected() if server.hosts else "the address printed with the URL"
                return web.Response(status=403, text=f"403: Host {request.headers.get('Host', '')!r} is not this "
                                                     f"viewer's address (expected {expected})\n")
            return await handler(request)
        finally:
            if server.connections is not None:
                server.connections.request_ended(request.protocol)

    @web.middleware
    async def require_token(request, handler):
        if not token_ok(request, server):
            return web.Response(status=403, text="403: this page needs the token volcast view printed with its URL\n")
        return await handler(request)

    app = web.Application(middlewares=[guarded, require_token], client_max_size=MAX_MESSAGE)

    with open(os.path.join(STATIC, "index.html"), encoding="utf-8") as f:
        page = f.read()
    # (the page's own files are asked for with the token too)
    for name in ("viewer.css", "viewer.js"):
        page = page.replace(f'"static/{name}"', f'"static/{name}?token={server.token}"')

    async def index(request):
        return web.Response(text=page, content_type="text/html", headers={"Cache-Control": "no-store"})

    async def static(request):
        name = request.match_info["name"]
        if name not in ("viewer.js", "viewer.css"):
            raise web.HTTPNotFound()
        return web.FileResponse(os.path.join(STATIC, name), headers={"Cache-Control": "no-store"})

    def session_of(request):
        s = server.sessions.get(request.query.get("session", ""))
        if s is None:
            raise web.HTTPNotFound(text="no such session (the page's connection is closed)\n")
        return s

    async def scene_json(request):
        s = session_of(request)
        body = json.dumps(server.source.saved(s.scene), indent=1)
        return web.Response(text=body, content_type="application/json",
                            headers={"Content-Disposition": 'attachment; filename="volcast-scene.json"'})

    async def frame_exr(request):
        s = session_of(request)
        which = request.query.get("which", "full")
        if which not in ("full", "shown"):
            raise web.HTTPBadRequest(text="which: expected full or shown\n")
        try:
            rgba = await s.full_frame()
        except Superseded:
            raise web.HTTPServiceUnavailable(text="the viewer is stopping\n")
        except Exception as e:  # (a view the renderer refuses: said, not a traceback)
            raise web.HTTPInternalServerError(text=f"the frame failed: {e}\n")
        if which == "shown" and s.shown is not None and s.shown.shape == rgba.shape:
            rgba = s.shown.astype(np.float32)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "frame.exr")
            volcast.write_exr(rgba, path)
            with open(path, "rb") as f:
                data = f.read()
        return web.Response(body=data, content_type="image/x-exr",
                            headers={"Content-Disposition": 'attachment; filename="volcast-frame.exr"'})

    async def websocket(request):
        # A browser sends the page's Origin: another site's page (or a file's, "null") gets 403
        origin = request.headers.get("Origin")
        if origin is not None and not server.hosts.allows_origin(origin):
            return web.Response(status=403, text=f"403: Origin {origin!r} is not this viewer's page (expected "
                                                 f"http:// and {server.hosts.expected()})\n")
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=30)
        await ws.prepare(request)
        if len(server.sessions) >= server.max_sessions:
            await ws.send_json({"type": "error", "message": f"this viewer serves at most {server.max_sessions} pages "
                                f"at once (volcast view --max-sessions): close another and reload this one"})
            await ws.close(code=1013, message=b"too many sessions")
            return ws
        session = Session(server, ws)
        server.sessions[session.id] = session
        tasks = [asyncio.create_task(session.render_loop()), asyncio.create_task(session.send_loop())]
        try:
            await ws.send_json(session.hello())
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    try:
                        data = json.loads(msg.data)
                        if not isinstance(data, dict) or data.get("type") != "state":
                            raise BadMessage("expected a JSON object {\"type\": \"state\", ...}")
                        session.apply(data)
                        if "quality" in data:  # (the page shows the step the preset set)
                            await ws.send_json({"type": "render", "render": json.loads(session.scene.state_json())["render"]})
                        if isinstance(data.get("transfer"), dict) and "preset" in data["transfer"]:
                            await ws.send_json({"type": "transfer",
                                                "points": [list(p) for p in session.scene.transfer.control_points]})
                    except Exception as e:  # a bad message: answered, nothing changed
                        await ws.send_json({"type": "error", "message": str(e)})
                elif msg.type == WSMsgType.BINARY:
                    await ws.send_json({"type": "error", "message": "expected text (JSON) messages"})
        except (ConnectionResetError, asyncio.CancelledError):
            pass
        finally:
            for t in tasks:
                t.cancel()
            server.sessions.pop(session.id, None)
        return ws

    app.router.add_get("/", index)
    app.router.add_get("/static/{name}", static)
    app.router.add_get("/scene.json", scene_json)
    app.router.add_get("/frame.exr", frame_exr)
    app.router.add_get("/ws", websocket)
    return app


def main(argv=None):
    p = argparse.ArgumentParser(prog="volcast view", description="Explore a volume in the browser, rendered by volcast")
    p.add_argument("scene", nargs="?", help="a scene file or a volume file (default: the paper scene)")
    p.add_argument("--port", type=int, default=0, help="the port (0: any free port; the default)")
    p.add_argument("--host", default="127.0.0.1",
                   help="the address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--no-open", action="store_true", help="do not start a browser")
    p.add_argument("--backend", default="auto", help="auto | opencl | scalar (as volcast render)")
    p.add_argument("--draft-ms", type=float, default=DRAFT_MS,
                   help=f"the drafts' render time aimed at while dragging, ms (their size follows it; default {DRAFT_MS:g})")
    p.add_argument("--passes", type=int, default=PASSES,
                   help=f"jittered passes averaged after the full frame, at most (0 to 256; default {PASSES})")
    p.add_argument("--max-sessions", type=int, default=MAX_SESSIONS,
                   help=f"pages (tabs) served at once, at most (default {MAX_SESSIONS})")
    p.add_argument("--max-pixels", type=int, default=MAX_PIXELS,
                   help=f"pixels of a page's view, at most (default {MAX_PIXELS} = 2048^2)")
    p.add_argument("--max-connections", type=int, default=guard.MAX_CONNECTIONS,
                   help=f"connections open at once, at most (default {guard.MAX_CONNECTIONS}; less where the "
                        "process's file limit needs)")
    p.add_argument("--idle-timeout", type=float, default=guard.IDLE_SECONDS,
                   help=f"seconds a connection may stay open without a request in progress (one whose headers "
                        f"are not all read, or between requests; default {guard.IDLE_SECONDS:g})")
    a = p.parse_args(argv)
    if not 0 <= a.port <= 65535:
        p.error(f"--port: expected 0 to 65535, got {a.port}")
    if not 0 <= a.passes <= 256:
        p.error(f"--passes: expected 0 to 256, got {a.passes}")
    if not (math.isfinite(a.draft_ms) and 1 <= a.draft_ms <= 10000):
        p.error(f"--draft-ms: expected 1 to 10000, got {a.draft_ms:g}")
    for name, value, lo, hi in (("--max-sessions", a.max_sessions, 1, 1000), ("--max-pixels", a.max_pixels, 256, MAX_SIDE ** 2),
                                ("--max-connections", a.max_connections, 4, 100000)):
        if not lo <= value <= hi:
            p.error(f"{name}: expected {lo} to {hi}, got {value}")
    if not (math.isfinite(a.idle_timeout) and 0.1 <= a.idle_timeout <= 3600):
        p.error(f"--idle-timeout: expected 0.1 to 3600 seconds, got {a.idle_timeout:g}")
    try:
        loopback = ipaddress.ip_address(a.host).is_loopback
    except ValueError:
        loopback = a.host == "localhost"
    if not loopback:
        print(f"volcast view: warning: listening on {a.host}: anyone who can reach it and has the URL's token "
              "can drive this viewer (and read the frames); the default, 127.0.0.1, is this machine only",
              file=sys.stderr)
    try:
        source = Source(a.scene)
        server = Server(source, a.backend, a.passes, a.draft_ms, a.max_sessions, a.max_pixels)
    except Exception as e:  # (volcast's InputError among them: the message names the file and key)
        print(f"volcast view: error: {e}", file=sys.stderr)
        return 1

    async def serve():
        loop = asyncio.get_running_loop()
        # Errors of the loop (accept() out of file descriptors) and of aiohttp: a few lines a
        # period, not one a connection
        loop.set_exception_handler(guard.exception_logger(server.log))
        handler = logging.Handler()
        handler.emit = lambda record: server.log(f"volcast view: {record.getMessage()}" +
                                                 (f": {record.exc_info[1]!r}" if record.exc_info else ""))
        for name in ("aiohttp", "asyncio"):
            logging.getLogger(name).addHandler(handler)
            logging.getLogger(name).propagate = False
        runner = web.AppRunner(make_app(server), access_log=None)
        await runner.setup()
        server.connections = guard.ConnectionGuard(runner.server, guard.connection_cap(a.max_connections),
                                                   a.idle_timeout, server.log)
        try:
            listener = await loop.create_server(server.connections, a.host, a.port, reuse_address=True,
                                                backlog=guard.BACKLOG)
        except OSError as e:
            print(f"volcast view: error: cannot listen on {a.host}:{a.port}: {e.strerror}", file=sys.stderr)
            return 1
        port = listener.sockets[0].getsockname()[1]
        server.hosts = guard.Hosts(a.host, port)
        sweep = asyncio.create_task(server.connections.sweep())
        host = f"[{a.host}]" if ":" in a.host else a.host
        url = f"http://{host}:{port}/?token={server.token}"
        print(url, flush=True)
        print(f"volcast view: {source.name} on {server.device}; Ctrl-C stops", file=sys.stderr, flush=True)
        # The browser: off the loop, and the token on no command line (guard.BrowserOpener)
        opener = None if a.no_open else guard.BrowserOpener(url)
        if opener:
            opener.start()
        stop = asyncio.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        try:
            await stop.wait()
        finally:
            # The frame in flight stops at its next band of rows; the connections close
            server.shutdown()
            sweep.cancel()
            listener.close()
            for protocol in list(server.connections.open):
                server.connections.close(protocol)
            await runner.cleanup()
            if opener:
                opener.remove()
        return 0

    try:
        return asyncio.run(serve())
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
