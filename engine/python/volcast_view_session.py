"""volcast view's sessions (engine/python/volcast_view.py serves them): one page's view, the
messages that change it (each checked by volcast's own validation and volcast_view_checks
before it is applied), and the frames it is sent: drafts while the user drags, the full
frame, then jittered passes averaged until they converge; a newer view supersedes the frame
in progress. The limits of a view and of the server are the constants below.
"""

import asyncio
import json
import math
import secrets
import struct

import numpy as np

import volcast
from volcast_view_checks import VALUE_LIMIT, BadMessage, check_view, locked_keys, refused_choices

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
MESSAGE_KEYS = {"type", "seq", "interacting", "viewport", "camera", "transfer", "render", "quality", "lights",
                "colormap"}
COLORMAP_KEYS = {"name", "window", "level"}
VIEWS = ("anterior", "posterior", "left", "right", "superior", "inferior")  # the CLI's --view
LIGHTS = ("scene", "headlight", "none")  # the scene's own lights, one along the view (turning with it), none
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


def patient(scene):
    """The patient frame the CLI's --view uses ('' where the file gives none: the grid's axes
    taken as RAS), with the world's direction toward each of R, L, A, P, S, I"""
    frame = volcast.patient_frame(scene)
    return {"frame": frame, "directions": {d: volcast.anatomical_direction(frame, d) for d in "RLAPSI"}}


def views(scene):
    """The six anatomical views, each as the direction from the centre to the eye and the up
    of the CLI's --view (volcast.anatomical_view): the page keeps the centre and the distance"""
    frame, out = volcast.patient_frame(scene), {}
    for name in VIEWS:
        c = volcast.anatomical_view(scene.camera, name, frame)
        offset = [e - o for e, o in zip(c.eye, c.center)]
        r = math.sqrt(sum(x * x for x in offset))
        out[name] = {"direction": [x / r for x in offset], "up": list(c.up)}
    return out


class Session:
    """One page's view and its frames"""

    def __init__(self, server, ws):
        self.server = server
        self.ws = ws
        self.id = secrets.token_hex(8)
        self.scene = server.source.scene.copy()
        self.scene.set(passes=0)  # (the session refines a view itself, pass by pass; render.passes is what it saves)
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
        self.light = "scene"    # the lights of the view: LIGHTS
        self.full_metadata = {}  # the full frame's EXR metadata (the CLI's)
        self.passes_shown = 1    # the frames `shown` averages: the full frame and the passes so far
        self.opacity = None      # the control points a colour map takes its opacity from (None: the view's own)

    def hello(self):
        s = self.server.source
        state = json.loads(self.scene.state_json())
        sp = self.scene.volume.spacing
        return {
            "type": "hello", "session": self.id, "name": s.name, "device": self.server.device,
            "dims": list(self.scene.volume.dims), "range": list(s.range), "histogram": s.histogram,
            "finest_spacing": float(min(sp)), "editable": s.editable, "max_pixels": self.server.max_pixels,
            "locked": locked_keys(self.scene), "refused": refused_choices(self.scene),
            "transfer": {"kind": self.scene.transfer.kind,
                         "points": [list(p) for p in self.scene.transfer.control_points]},
            "presets": [p["name"] for p in volcast.transfer_presets()],
            "preset": self.scene.transfer_preset,
            "camera": state["camera"], "render": state["render"],
            "shaded": state["render"]["shading"] if state["render"].get("shading") is not None else bool(state["lights"]),
            "patient": patient(self.scene), "views": views(self.scene),
            "colormaps": [c["name"] for c in volcast.colormaps() if not c["categorical"]],
            "labels": [[label, *rgba] for label, rgba in sorted(s.labels.items())],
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
            trial.transfer = self.transfer_of(msg["transfer"], trial)
        opacity = self.opacity if "transfer" not in msg else None  # (new control points: a map takes theirs)
        if "colormap" in msg:
            if opacity is None:  # (a copy: trial.transfer is the scene's own, which the map replaces)
                t = trial.transfer
                opacity = t if t.kind != "points" else volcast.TransferFunction.points(
                    [tuple(p) for p in t.control_points], t.opacity_unit_distance)
            trial.transfer = self.colormap_transfer(msg["colormap"], opacity)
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
        light = msg.get("lights", self.light)
        if light not in LIGHTS:
            raise BadMessage(f"lights: expected one of {', '.join(LIGHTS)}, got {json.dumps(light)[:40]}")
        if light == "headlight":  # (along the view: set again whenever the camera moves)
            cam = trial.camera
            trial.set(lights=[{"type": "directional", "direction": [c - e for c, e in zip(cam.center, cam.eye)]}])
        elif light == "none":
            trial.set(lights=[])
        elif "lights" in msg:
            trial.set(lights=json.loads(self.server.source.scene.state_json())["lights"])
        if "interacting" in msg and not isinstance(msg["interacting"], bool):
            raise BadMessage("interacting: expected true or false")
        if "seq" in msg and not (isinstance(msg["seq"], int) and not isinstance(msg["seq"], bool)):
            raise BadMessage("seq: expected an integer")
        # What the renderers would refuse only when the frame starts
        check_view(trial, self.server.float_renderer or json.loads(trial.state_json())["render"]["precision"] == "float")
        self.scene = trial
        self.light = light
        self.opacity = opacity
        self.interacting = bool(msg.get("interacting", False))
        self.seq = msg.get("seq", self.seq)
        self.version += 1
        self.full = None
        self.wake.set()

    def transfer_of(self, t, trial):
        """The transfer function of a message's transfer {"points"}, {"labels"} or {"preset"}"""
        if not isinstance(t, dict) or len(t) != 1 or not ({"points", "preset", "labels"} & set(t)):
            raise BadMessage("transfer: expected {\"points\": [[value, r, g, b, a], ...]}, {\"labels\": {label: "
                             "[r, g, b, a], ...}} or {\"preset\": name}")
        if not self.server.source.editable:
            raise BadMessage("transfer: this scene's transfer functions (by label, or of several volumes) are not "
                             "edited here")
        unit = trial.transfer.opacity_unit_distance
        if "points" in t:
            pts = t["points"]
            if not (isinstance(pts, list) and 1 <= len(pts) <= 256 and all(
                    isinstance(p, list) and len(p) == 5 and all(is_finite_number(x) for x in p) for p in pts)):
                raise BadMessage("transfer.points: expected 1 to 256 points [value, r, g, b, a] of finite numbers")
            return volcast.TransferFunction.points([tuple(float(x) for x in p) for p in pts], unit)
        if "labels" in t:
            return volcast.TransferFunction.labels(self.labels_of(t["labels"]), unit)
        if not isinstance(t["preset"], str):
            raise BadMessage("transfer.preset: expected a preset's name")
        return volcast.preset_transfer(t["preset"], trial.volume, unit)

    def labels_of(self, given):
        """The label map of a message's transfer.labels {"LABEL": [r, g, b, a], ...}: the scene's
        labels (a label left out is transparent), each colour >= 0, the opacity in [0, 1]"""
        own = self.server.source.labels
        if not own:
            raise BadMessage("transfer.labels: this scene's transfer function is not a label map")
        if not isinstance(given, dict):
            raise BadMessage("transfer.labels: expected an object {label: [r, g, b, a], ...}")
        out = {}
        for key, c in given.items():
            label = int(key) if isinstance(key, str) and key.lstrip("-").isdigit() and len(key) < 20 else None
            if label not in own:
                listed = ", ".join(str(k) for k in sorted(own)[:10]) + (", ..." if len(own) > 10 else "")
                raise BadMessage(f"transfer.labels: {json.dumps(key)[:40]} is not one of this scene's labels ({listed})")
            if not (isinstance(c, list) and len(c) == 4 and all(is_finite_number(x) for x in c) and
                    all(0 <= x <= VALUE_LIMIT for x in c[:3]) and 0 <= c[3] <= 1):
                raise BadMessage(f"transfer.labels.\"{label}\": expected [r, g, b, a], colours in [0, {VALUE_LIMIT:g}] and "
                                 f"the opacity in [0, 1], got {json.dumps(c)[:80]}")
            out[label] = tuple(float(x) for x in c)
        return out

    def colormap_transfer(self, c, opacity):
        """The transfer function of the message's colormap {"name", "window", "level"} over the
        control points `opacity`: the CLI's --colormap NAME --window W --level L, whose range
        is the volume's where neither is given"""
        c = object_of(c, COLORMAP_KEYS, "colormap")
        if not self.server.source.editable:
            raise BadMessage("colormap: this scene's transfer functions (by label, or of several volumes) are not "
                             "edited here")
        ramps = [m["name"] for m in volcast.colormaps() if not m["categorical"]]
        if c.get("name") not in ramps:
            raise BadMessage(f"colormap.name: expected one of {', '.join(ramps)}, got {json.dumps(c.get('name'))[:40]}")
        lo, hi = self.server.source.range
        if not hi > lo:
            hi = lo + 1
        window, level = c.get("window", hi - lo), c.get("level", 0.5 * (lo + hi))
        if not (is_finite_number(window) and window > 0):
            raise BadMessage(f"colormap.window: expected a number > 0 (the width of values the colour map spans), "
                             f"got {json.dumps(window)[:40]}")
        if not is_finite_number(level):
            raise BadMessage(f"colormap.level: expected a finite number (the value at the map's centre), "
                             f"got {json.dumps(level)[:40]}")
        if opacity.kind != "points":
            raise BadMessage(f"colormap: takes its opacity from control points; this view's transfer function is "
                             f"{opacity.kind}: pick a preset or start control points first")
        return volcast.colormap_transfer(c["name"], level - 0.5 * window, level + 0.5 * window, opacity)

    def draft_scene(self):
        s = self.scene.copy()
        cam = s.camera
        cam.width = max(16, round(cam.width * self.draft_scale))
        cam.height = max(16, round(cam.height * self.draft_scale))
        s.camera = cam
        # A multiscale volume drafts on the coarsest level whose voxel covers at most a pixel of
        # the draft, never a finer one than the view's (docs/model.md 15.2)
        if s.level_count > 1:
            view = s.level
            s.set(level="auto")
            if s.level < view:
                s.set(level=view)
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

    def header(self, kind, seq, ms, stats, fmt, width, height, k=0, converged=False, estimate=None):
        h = {"type": "frame", "kind": kind, "seq": seq, "pass": k, "converged": converged, "format": fmt,
             "width": width, "height": height, "render_ms": round(ms, 2), "device": stats.get("device", self.server.device),
             "backend": stats.get("backend", ""), "level": stats.get("level", 0)}
        if estimate is not None:
            h["estimate"] = estimate  # (the full frame's, with render.tolerance: rmse, max, tolerance, met)
        return h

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
        # With render.tolerance the full frame is estimated: the passes stop (none run) once the
        # estimate is under the tolerance (docs/model.md 18.1)
        estimate = await srv.run(srv.estimate, s) if srv.tolerance > 0 and v == self.version else None
        if v != self.version:
            return  # the view changed while it rendered: dropped, the newer one renders
        self.good = self.scene
        self.full, self.full_metadata = rgba, stats.get("metadata", {})
        self.shown, self.passes_shown = rgba.astype(np.float64), 1
        w, h = s.camera.width, s.camera.height
        met = estimate is not None and estimate["met"]
        passes = 0 if met else srv.passes
        self.post(self.header("full", seq, ms, stats, fmt, w, h, 0, passes == 0, estimate), data)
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
                self.shown, self.passes_shown = mean, n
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
            self.full, _, stats, *_ = await self.server.run(self.server.render_and_encode, s, False)
            self.full_metadata = stats.get("metadata", {})
        return self.full
