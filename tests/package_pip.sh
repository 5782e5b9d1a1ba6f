#!/usr/bin/env bash
# `pip install .` from a clone (pyproject.toml, scikit-build-core): in a new virtual
# environment (with Debian's site packages, for NumPy, aiohttp and Pillow), the module, the
# viewer and the batch import without PYTHONPATH, a frame renders, and `volcast-view` serves
# its page. pip fetches the build backend from PyPI: where PyPI cannot be reached the test
# says so and is skipped (ctest's SKIP_RETURN_CODE 77), as nothing else could build it.
#
# Usage: tests/package_pip.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
if ! /usr/bin/python3 -c "import urllib.request; urllib.request.urlopen('https://pypi.org/simple/scikit-build-core/', timeout=10)" 2>/dev/null; then
  echo "package_pip: PyPI cannot be reached: pip cannot fetch scikit-build-core, the build backend; skipped"
  exit 77
fi
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
# (a clean copy of the tracked tree, as a clone is: no build directories)
mkdir -p "$work/src"
if git -C "$src" rev-parse --git-dir >/dev/null 2>&1; then
  git -C "$src" ls-files -z --cached --others --exclude-standard | (cd "$src" && tar --null -T - -cf -) | (cd "$work/src" && tar -xf -)
else
  (cd "$src" && tar --exclude='./build*' -cf - .) | (cd "$work/src" && tar -xf -)
fi
env -u PYTHONPATH "$work/venv/bin/pip" install -q "$work/src" >"$work/pip.log" 2>&1 || { tail -40 "$work/pip.log"; exit 1; }
cd "$work"
SRC=$src env -u PYTHONPATH "$work/venv/bin/python" - <<'PY'
import os, sys
import volcast, volcast_view, volcast_batch  # noqa: F401
assert volcast.__file__.startswith(sys.prefix), volcast.__file__
import importlib.metadata, re
cmake = open(os.path.join(os.environ["SRC"], "CMakeLists.txt")).read()
assert importlib.metadata.version("volcast") == re.search(r"project\(volcast VERSION ([0-9.]+)", cmake).group(1)
scene = volcast.default_scene()
cam = scene.camera
cam.width, cam.height = 24, 18
scene.camera = cam
rgba = volcast.Renderer("scalar").render(scene)
assert rgba.shape == (18, 24, 4) and rgba[..., 3].max() > 0.5
assert os.path.exists(os.path.join(os.path.dirname(volcast_view.__file__), "volcast_view_static", "viewer.js"))
print("package_pip: imported from", os.path.dirname(volcast.__file__))
PY
# The viewer's entry point serves its page with its token
env -u PYTHONPATH "$work/venv/bin/volcast-view" --no-open --backend scalar --passes 0 >"$work/view.out" 2>"$work/view.err" &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do [[ -s $work/view.out ]] && break; sleep 0.2; done
url=$(head -1 "$work/view.out")
[[ $url == http://127.0.0.1:*/?token=* ]] || { cat "$work/view.err"; echo "package_pip: volcast-view printed '$url'"; exit 1; }
/usr/bin/python3 -c "import sys, urllib.request; assert b'viewer.js' in urllib.request.urlopen(sys.argv[1], timeout=30).read()" "$url"
echo "package_pip: volcast-view served $url"
