"""volcast view's checks of a view before it renders, and the histogram of the volume.

The renderers refuse some scenes only when a frame starts (engine/src/render_common.cpp,
check_renderable and check_value_bounds: float's range, segments per ray, colour bounds, what
several volumes and functions by label take). check_view() makes the same checks, for what
the page's messages can change, on the view a message would make, so the message is refused
with the key and the value (the render loop still answers whatever else a frame raises).
"""
import json
import math

import numpy as np

FLOAT_LENGTHS = (1e-30, 1e30)   # lengths float renderers compute with (check_renderable)
VALUE_LIMIT = 1e30              # colours and their products (check_value_bounds)
FLT_MAX = float(np.finfo(np.float32).max)
FLT_MIN = float(np.finfo(np.float32).tiny)
MAX_SEGMENTS = 16777216.0       # 2^24 segments a ray (kMaxSegmentsPerRay)
HISTOGRAM_CHUNK = 1 << 20       # voxels converted to float64 at a time


class BadMessage(ValueError):
    """A message from the page that changes nothing"""


def locked_keys(scene):
    """The render keys the page may not change for this scene, each with why: several
    volumes take composite mode (docs/model.md 14), functions by label composite mode (5(g))"""
    if scene.volume_count > 1:
        return {"mode": "several volumes (docs/model.md section 14) render in composite mode"}
    if scene.label_volume is not None:
        return {"mode": "transfer functions by label (docs/model.md section 5(g)) classify composite samples"}
    return {}


def box_of(volume):
    lo = [float(o) for o in volume.origin]
    hi = [o + (n - 1) * d for o, n, d in zip(lo, volume.dims, volume.spacing)]
    return lo, hi


def check_view(scene, float_arithmetic):
    """BadMessage naming the key and the value when a frame of `scene` would be refused;
    `float_arithmetic`: the renderer computes in float (OpenCL, or precision float)"""
    state = json.loads(scene.state_json())
    cam, render = state["camera"], state["render"]
    lo, hi = box_of(scene.volume)
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    diagonal = math.dist(lo, hi)

    def float_length(key, shown, x):
        m = abs(x)
        if float_arithmetic and m != 0 and not FLOAT_LENGTHS[0] <= m <= FLOAT_LENGTHS[1]:
            raise BadMessage(f"{key}: {shown} is outside [1e-30, 1e30] (relative to the box centre for positions), "
                             "the range float renderers compute with")

    # The camera: positions relative to the box centre, the orthographic height
    for key in ("eye", "center"):
        for a in range(3):
            float_length(f"camera.{key}", json.dumps(cam[key]), cam[key][a] - centre[a])
    if cam["projection"] == "orthographic":
        float_length("camera.view_height", f"{cam['view_height']:g}", cam["view_height"])
    # The step: a ray along the diagonal takes diagonal / step segments, at most 2^24
    step = render["step"]
    if diagonal / step > MAX_SEGMENTS:
        raise BadMessage(f"render.step: {step:g} is too small for this volume: a ray could take {diagonal / step:.4g} "
                         f"segments, volcast renders at most 2^24 = 16777216: expected a step of at least "
                         f"{diagonal / MAX_SEGMENTS:.3g}")
    float_length("render.step", f"{step:g}", step)
    # Colours: the background, the control points' colours and values
    background = render.get("background")
    if isinstance(background, list) and max(background) > VALUE_LIMIT:
        raise BadMessage(f"render.background: {json.dumps(background)} reaches beyond {VALUE_LIMIT:g}, which float "
                         "images keep finite with room for products: expected smaller values")
    colour = 0.0
    if scene.transfer.kind == "points" and scene.label_volume is None:
        points = scene.transfer.control_points
        for i, p in enumerate(points):
            if max(p[1:4]) > VALUE_LIMIT:
                raise BadMessage(f"transfer.points[{i}]: the colour {json.dumps(list(p[1:4]))} reaches beyond "
                                 f"{VALUE_LIMIT:g}, which float images keep finite with room for products: expected "
                                 "smaller values")
            colour = max(colour, *p[1:4])
            m = abs(p[0])
            if float_arithmetic and m != 0 and not FLT_MIN <= m <= FLT_MAX:
                raise BadMessage(f"transfer.points[{i}]: the value {p[0]:g} is outside float's normal range "
                                 "(1.2e-38 to 3.4e38), which float renderers compute with")
            if float_arithmetic and i > 0 and p[0] - points[i - 1][0] > FLT_MAX:
                raise BadMessage(f"transfer.points[{i}]: the span from the previous point, {p[0] - points[i - 1][0]:g}, "
                                 "is beyond float's largest value (3.4e38)")
    # The average mode integrates value x length along a ray
    if float_arithmetic and render["mode"] == "average":
        v_lo, v_hi = scene.volume.range()
        integral = max(abs(float(v_lo)), abs(float(v_hi))) * diagonal
        if integral > FLT_MAX:
            raise BadMessage(f"render.mode: average integrates value x length along a ray, up to {integral:.3g} here, "
                             "beyond float's largest value (3.4e38): expected another mode")
    # Shaded (and isosurface) colours: ka ambient c + sum_i S_i I_i falloff_i (kd c + spec), by
    # Whitted's gain, with spec <= ks D_max / (pi 1e-4) (Cook-Torrance) or ks (check_value_bounds)
    lights, material = state.get("lights", []), state.get("material", {})
    if colour > 0 and (render.get("shading", bool(lights)) or render["mode"] == "isosurface"):
        ks, kd, ka = material.get("ks", 0.0), material.get("kd", 0.0), material.get("ka", 0.0)
        m2 = material.get("roughness", 1.0) ** 2
        d_max = 1 / m2 if m2 <= 0.5 else 4 * m2 * math.exp(1 / m2 - 2)  # Beckmann D's largest value
        spec = ks * d_max / (math.pi * 1e-4) if material.get("model") == "cook-torrance" else ks
        total = ka * max(state.get("ambient", [0.0])) * colour
        for light in lights:
            falloff = 1.0
            if light.get("type") == "point":
                d = math.hypot(*(max(a - p, 0.0, p - b) for a, b, p in zip(lo, hi, light["position"])))
                falloff = 1 / (d * d) if d > 0 else 1.0
            total += max(light.get("intensity", [1.0])) * falloff * (kd * colour + spec)
        if render["mode"] == "isosurface":
            gain = ks + material.get("kt", 0.0)
            total *= sum(gain ** d for d in range(render.get("max_depth", 3) + 1))
        if total > VALUE_LIMIT:
            raise BadMessage(f"transfer: a shaded colour could reach {total:.3g}, beyond {VALUE_LIMIT:g}, which float "
                             "images keep finite: expected smaller control-point colours")
    # What several volumes, and functions by label, take
    if scene.volume_count > 1:
        several = " (several volumes, docs/model.md section 14)"
        if render["mode"] != "composite":
            raise BadMessage(f"render.mode: {render['mode']!r} is not supported{several}: expected 'composite'")
        if render["interpolation"] not in ("trilinear", "nearest"):
            raise BadMessage(f"render.interpolation: {render['interpolation']!r} is not supported{several}: expected "
                             "'trilinear' or 'nearest'")
        if render["quadrature"] != "midpoint":
            raise BadMessage(f"render.quadrature: {render['quadrature']!r} is not supported{several}: expected 'midpoint'")
    if scene.label_volume is not None and render["mode"] != "composite":
        raise BadMessage(f"render.mode: {render['mode']!r} classifies one value a ray; transfer functions by label "
                         "classify each composite sample: expected 'composite'")


def histogram(voxels, lo, hi, bins=128):
    """Counts of the voxels in `bins` equal bins over [lo, hi], in float64 (a float32 range
    near FLT_MAX overflows float32's hi - lo); a range of one value (or too narrow for float64
    to split) counts every voxel in the first bin; non-finite voxels are not counted"""
    counts = np.zeros(bins, np.int64)
    lo, hi = float(lo), float(hi)
    span = hi - lo
    flat = np.asarray(voxels).reshape(-1)
    degenerate = not (math.isfinite(lo) and math.isfinite(span) and span > 0 and lo + span / bins != lo)
    for start in range(0, flat.size, HISTOGRAM_CHUNK):
        x = flat[start:start + HISTOGRAM_CHUNK].astype(np.float64)
        x = x[np.isfinite(x)]
        if degenerate:
            counts[0] += x.size
            continue
        index = np.clip(np.floor((x - lo) / span * bins), 0, bins - 1).astype(np.int64)
        counts += np.bincount(index, minlength=bins)
    return [int(c) for c in counts]
