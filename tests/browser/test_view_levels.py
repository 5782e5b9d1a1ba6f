"""volcast view on a multiscale volume (docs/model.md 15.2): while the user drags, the drafts
render on the coarsest level whose voxel covers at most a pixel of the draft (with a renderer of
their own), and the full frame and its passes on the view's level, full resolution here.
"""
import asyncio
import json
import os
import subprocess

import pytest

from conftest import CLI, Viewer
from test_view_server import release_after_a_draft, session

import volcast

if os.environ.get("CI"):
    import aiohttp  # noqa: F401  (CI installs it: its absence is a failure there)
else:
    pytest.importorskip("aiohttp")


@pytest.fixture(scope="module")
def store_scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("levels")
    gen = d / "gen.json"
    gen.write_text(json.dumps({"volume": {"generator": "marschner-lobb", "dims": [132, 132, 132]}}))
    subprocess.run([CLI, "convert", str(gen), str(d / "ml.ome.zarr")], check=True, capture_output=True)
    scene = {"volume": {"file": "ml.ome.zarr"},
             "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.8]]},
             "lights": [], "camera": {"width": 128, "height": 96}}
    path = d / "ml.json"
    path.write_text(json.dumps(scene))
    return str(path)


def test_drafts_render_a_coarser_level_and_the_full_frame_the_views(store_scene):
    # The level a draft of the default view of `width` x `height` asks for, as the library chooses it
    def level_at(width, height):
        s = volcast.load_scene(store_scene)
        assert s.level_count == 3 and s.level == 0
        cam = s.camera
        cam.width, cam.height = width, height
        s.camera = cam
        s.set(level="auto")
        return s.level
    want = level_at(64, 48)
    assert want >= 1  # (else this case would not tell a coarser draft from a full-resolution one)

    v = Viewer([store_scene, "--passes", "1"], os.path.dirname(store_scene))
    try:
        async def run():
            client, ws, _ = await session(v)
            for i in range(6):
                await ws.send_json({"type": "state", "seq": i, "interacting": True, "viewport": [128, 96],
                                    "camera": {"fov_y": 30 + 0.001 * i}})
            seen = await release_after_a_draft(ws, {"type": "state", "seq": 100, "interacting": False,
                                                    "viewport": [128, 96]})
            drafts = [h for h in seen if h["kind"] == "draft"]
            assert drafts and drafts[0]["width"] == 64 and drafts[0]["height"] == 48
            assert drafts[0]["level"] == want
            # (later drafts are sized by their render time: each at the level its size asks for)
            assert all(h["level"] == level_at(h["width"], h["height"]) for h in drafts)
            final = [h for h in seen if h["seq"] == 100]
            assert final[0]["kind"] == "full" and final[0]["width"] == 128
            assert all(h["level"] == 0 for h in final)
            await ws.close()
            await client.close()
        asyncio.run(run())
    finally:
        v.close()
