"""What the viewer's tests share: a `volcast view` server started on a scene, its URL and
token, and (for the browser tests) Debian's chromium driven headless by selenium.

Run by ctest as `view` (tests/CMakeLists.txt) with PYTHONPATH at the built module, VOLCAST_CLI
the built CLI. .ci/setup installs python3-aiohttp, python3-pil, chromium, chromium-driver and
python3-selenium; under CI=true a missing one fails instead of skipping.
"""
import json
import os
import subprocess
import time
import urllib.parse

import pytest

SOURCE_DIR = os.environ.get("VOLCAST_SOURCE_DIR",
                            os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.environ.get("VOLCAST_CLI", os.path.join(SOURCE_DIR, "build", "apps", "volcast"))

# A small scene of control points over the Marschner-Lobb field, shaded: quick to render
ML_SCENE = {
    "volume": {"generator": "marschner-lobb", "dims": [40, 40, 40]},
    "transfer": {"points": [[0, 0, 0, 0, 0], [0.45, 0, 0, 0, 0], [0.6, 1, 0.6, 0.2, 0.3], [1, 1, 1, 1, 0.8]],
                 "opacity_unit_distance": 2},
    "lights": [{"type": "directional", "direction": [-1, -0.4, -0.8]}],
    "render": {"background": [0.05, 0.05, 0.08]},
}


class Viewer:
    """`volcast view ARGS` (with --no-open unless `open_browser`), its environment `env` and
    `preexec_fn` as subprocess.Popen takes them"""

    def __init__(self, args, cwd, open_browser=False, env=None, preexec_fn=None):
        self.proc = subprocess.Popen([CLI, "view", *([] if open_browser else ["--no-open"]), "--port", "0", *args],
                                     cwd=cwd, env=env, preexec_fn=preexec_fn,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline().strip()
        if not line.startswith("http://"):
            self.proc.kill()
            raise AssertionError(f"volcast view printed {line!r} first; stderr: {self.proc.stderr.read()}")
        self.url = line
        parts = urllib.parse.urlsplit(line)
        self.base = f"{parts.scheme}://{parts.netloc}"
        self.token = urllib.parse.parse_qs(parts.query)["token"][0]

    def close(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


@pytest.fixture(scope="module")
def ml_scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("scene")
    path = d / "ml.json"
    path.write_text(json.dumps(ML_SCENE))
    return str(path)


@pytest.fixture(scope="module")
def viewer(ml_scene):
    v = Viewer([ml_scene, "--passes", "3"], os.path.dirname(ml_scene))
    yield v
    v.close()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if os.environ.get("CI"):
        import selenium  # noqa: F401  (CI installs it: its absence is a failure there)
    else:
        pytest.importorskip("selenium")
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    downloads = tmp_path_factory.mktemp("downloads")
    o = Options()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1000,800"):
        o.add_argument(a)
    o.binary_location = "/usr/bin/chromium"
    o.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                        "download.prompt_for_download": False})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    d.downloads = str(downloads)
    yield d
    d.quit()


def wait_for(fn, timeout=300, what="the condition"):
    end = time.time() + timeout
    while time.time() < end:
        v = fn()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")
