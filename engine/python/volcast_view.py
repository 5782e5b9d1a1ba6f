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
import sys
import tempfile
import time

import threading

import numpy as np

import volcast
import volcast_view_guard as guard
from volcast_view_checks import BadMessage, box_of
from volcast_view_session import (DRAFT_MS, MAX_MESSAGE, MAX_PIXELS, MAX_SESSIONS, MAX_SIDE, PASSES, Session,
                                   Superseded)
from volcast_view_source import Source, display_bytes, encode

# aiohttp's server (WSMsgType, web), imported by main() while the scene is read on another
# thread (import_server: about 100 ms of the launch, docs/performance.md "volcast view")
web = WSMsgType = None


def import_server():
    global web, WSMsgType
    from aiohttp import WSMsgType, web  # noqa: F811  (the module's names, set here)


STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "volcast_view_static")
# The page's own files, asked for with the token (viewer.js and its parts, volcast_view_static/)
STATIC_FILES = ("viewer.css", "viewer_camera.js", "viewer_views.js", "viewer_overlay.js", "viewer_labels.js",
                "viewer_clips.js", "viewer.js")

class Server:
    def __init__(self, source, backend, passes=PASSES, draft_ms=DRAFT_MS, max_sessions=MAX_SESSIONS,
                 max_pixels=MAX_PIXELS):
        self.source = source
        self.passes = passes
        self.draft_ms = draft_ms
        self.max_sessions = max_sessions
        self.max_pixels = max_pixels
        self.renderer = volcast.Renderer(backend)
        # A multiscale volume's drafts render on a coarser level (docs/model.md 15.2) with a
        # renderer of their own, so that the view's level stays on the device between them
        self.backend = backend
        self.draft_renderer = None
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)  # one device, one frame at a time
        self.token = secrets.token_urlsafe(24)
        self.sessions = {}
        self.device = self.renderer.name
        # (the OpenCL kernel computes in float; the scalar renderer as the scene's precision says)
        self.float_renderer = self.renderer.name != "scalar"
        # render.tolerance (docs/model.md 18.1): the settings chosen once, at launch (as a batch
        # of `volcast render` keeps one choice); every full frame is then estimated
        self.tolerance = float(json.loads(source.scene.state_json())["render"].get("tolerance") or 0)
        self.tolerance_choice = ""
        if self.tolerance > 0:
            choice = volcast.choose_settings_for_tolerance(source.scene, self.tolerance,
                                                           float_arithmetic=self.float_renderer)
            source.scene = choice["scene"]
            self.tolerance_choice = choice["choice"]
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
        renderer = self.renderer
        if draft and scene.level != self.source.scene.level:
            if self.draft_renderer is None:
                self.draft_renderer = volcast.Renderer(self.backend)
            renderer = self.draft_renderer
        cost = self.cost_of(scene)
        if renderer is self.renderer and (self.last_cost is None or cost > 4 * self.last_cost):
            renderer.render(self.probe_of(scene), progress)
            self.last_cost = cost
        start = time.perf_counter()
        rgba = renderer.render(scene, progress)
        ms = 1000.0 * (time.perf_counter() - start)
        stats = dict(renderer.last_stats)
        stats["metadata"] = dict(renderer.last_metadata)  # (what the CLI's EXR of this frame holds)
        stats["level"] = scene.level
        shown = rgba if mean is None else mean(rgba)
        fmt, data = encode(shown, draft)
        return rgba, ms, stats, fmt, data

    @staticmethod
    def cost_of(scene):
        """The segments a ray of `scene` could take: the volume's diagonal over the step"""
        return math.dist(*box_of(scene.volume)) / json.loads(scene.state_json())["render"]["step"]

    @staticmethod
    def probe_of(scene):
        """`scene` at 16x16 pixels"""
        probe = scene.copy()
        cam = probe.camera
        cam.width = cam.height = 16
        probe.camera = cam
        return probe

    def estimate(self, scene):
        """In the render thread: the error estimate of a full frame of `scene` against
        render.tolerance (docs/model.md 18), for its header; None where the oracle refuses the
        scene (the frames go on without)"""
        try:
            e = volcast.estimate_error(scene, float_arithmetic=self.float_renderer)
        except volcast.Error:
            return None
        return {"rmse": e["rmse"], "max": e["max"], "tolerance": self.tolerance, "met": e["rmse"] <= self.tolerance,
                "seconds": round(e["seconds"], 4)}

    def warm_up(self):
        """In the render thread, while the page loads: the scene's 16x16 frame, which makes what
        a first frame derives (the program, the voxels on the device, gradients, skipping) and
        sets the rate a first frame's bands are cut by. A failure says nothing here: the page's
        own frame of the view answers it"""
        if self.closing or self.last_cost is not None:
            return
        try:
            self.renderer.render(self.probe_of(self.source.scene))
            self.last_cost = self.cost_of(self.source.scene)
        except Exception:  # noqa: BLE001  (the page's first frame reports it)
            pass

    async def run(self, fn, *args):
        return await asyncio.get_running_loop().run_in_executor(self.pool, fn, *args)

    def shutdown(self):
        """Stops the frame in flight (and any queued) so that exiting does not wait for it"""
        self.closing = True
        self.renderer.cancel()
        if self.draft_renderer is not None:
            self.draft_renderer.cancel()
        self.pool.shutdown(wait=False, cancel_futures=True)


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
    for name in STATIC_FILES:
        page = page.replace(f'"static/{name}"', f'"static/{name}?token={server.token}"')

    async def index(request):
        return web.Response(text=page, content_type="text/html", headers={"Cache-Control": "no-store"})

    async def static(request):
        name = request.match_info["name"]
        if name not in STATIC_FILES:
            raise web.HTTPNotFound()
        return web.FileResponse(os.path.join(STATIC, name), headers={"Cache-Control": "no-store"})

    def session_of(request):
        s = server.sessions.get(request.query.get("session", ""))
        if s is None:
            raise web.HTTPNotFound(text="no such session (the page's connection is closed)\n")
        return s

    async def scene_json(request):
        s = session_of(request)
        saved = server.source.saved(s.scene)
        # (the frame on screen: the full frame and the passes it has averaged so far)
        saved.setdefault("render", {})["passes"] = s.passes_shown - 1 if s.shown is not None else 0
        body = json.dumps(saved, indent=1)
        return web.Response(text=body, content_type="application/json",
                            headers={"Content-Disposition": 'attachment; filename="volcast-scene.json"'})

    async def frame_of(request):
        """The session's full-quality frame, or with which=shown the mean on screen, and its
        metadata (the CLI's, and volcast:passes, the jittered passes averaged with the frame)"""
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
        metadata = dict(s.full_metadata, passes=0)
        if which == "shown" and s.shown is not None and s.shown.shape == rgba.shape:
            rgba = s.shown.astype(np.float32)
            metadata["passes"] = s.passes_shown - 1  # (the jittered passes averaged with the frame)
        return rgba, metadata

    async def frame_exr(request):
        rgba, metadata = await frame_of(request)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "frame.exr")
            volcast.write_exr(rgba, path, metadata=metadata)
            with open(path, "rb") as f:
                data = f.read()
        return web.Response(body=data, content_type="image/x-exr",
                            headers={"Content-Disposition": 'attachment; filename="volcast-frame.exr"'})

    async def frame_png(request):
        # (what the page shows: over its grey, sRGB, 8 bits)
        rgba, _ = await frame_of(request)
        return web.Response(body=display_bytes(rgba, "png"), content_type="image/png",
                            headers={"Content-Disposition": 'attachment; filename="volcast-frame.png"'})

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
                        if (isinstance(data.get("transfer"), dict) and "preset" in data["transfer"]) or "colormap" in data:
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
    app.router.add_get("/frame.png", frame_png)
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
    # The scene read and the renderer made (both in C++, without the GIL) while aiohttp imports
    made = {}

    def make():
        try:
            made["server"] = Server(Source(a.scene), a.backend, a.passes, a.draft_ms, a.max_sessions, a.max_pixels)
        except BaseException as e:  # noqa: BLE001  (raised again below, in the main thread)
            made["error"] = e
    reader = threading.Thread(target=make, name="volcast view: the scene")
    reader.start()
    import_server()
    reader.join()
    if isinstance(made.get("error"), Exception):  # (volcast's InputError among them: the message names the file and key)
        print(f"volcast view: error: {made['error']}", file=sys.stderr)
        return 1
    if "error" in made:
        raise made["error"]  # (SystemExit: a scene that does not exist)
    server = made["server"]
    source = server.source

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
        # (the first frame's derived data made while the browser starts and loads the page: the
        # render thread takes the page's frames after it)
        loop.run_in_executor(server.pool, server.warm_up)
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
