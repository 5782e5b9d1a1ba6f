"""`volcast view`'s launch to first image (issue 33, docs/performance.md "volcast view: launch to
first image"): with Debian's chromium already running headless (its own start-up is not the
viewer's), each round launches `volcast view --no-open SCENE`, opens the URL it prints as soon as
it prints it, and reads from the page when the first frame was drawn (window.volcastStats.times,
in the page's clock, with performance.timeOrigin: milliseconds since the epoch, like the launch's
time). Prints one Markdown row a scene: the medians over the rounds of launch to the URL (the
server listening), launch to the first image drawn, and launch to the first full-size frame.

Usage: python3 bench/view_first_image.py VOLCAST_CLI SCENE [SCENE ...] [--size 512] [--rounds 5]
"""
import argparse
import os
import statistics
import subprocess
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait


def browser():
    o = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1200,900"):
        o.add_argument(arg)
    o.binary_location = "/usr/bin/chromium"
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def one(d, cli, scene, size):
    """(launch to URL, to first image, to first full frame), ms"""
    launched = time.time() * 1000
    proc = subprocess.Popen([cli, "view", "--no-open", "--port", "0", scene], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        url = proc.stdout.readline().strip()
        listening = time.time() * 1000
        d.get(f"{url}&size={size}")
        full = "return (window.volcastStats || {times: []}).times.find(t => t[1] !== 'draft')"
        WebDriverWait(d, 300, poll_frequency=0.01).until(lambda d: d.execute_script(full))
        origin = d.execute_script("return performance.timeOrigin")
        times = d.execute_script("return window.volcastStats.times")
        first = origin + times[0][0]
        first_full = origin + next(t for t, kind in times if kind != "draft")
        return listening - launched, first - launched, first_full - launched
    finally:
        proc.terminate()
        proc.wait(10)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("cli")
    p.add_argument("scenes", nargs="+")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args()
    d = browser()
    got = {}
    try:
        d.get("about:blank")
        for rnd in range(a.rounds + 1):  # (the first round warms the disk caches: not counted)
            for scene in a.scenes:
                r = one(d, a.cli, scene, a.size)
                if rnd > 0:
                    got.setdefault(scene, []).append(r)
    finally:
        d.quit()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"# {cpu}, {os.cpu_count()} CPUs; `volcast view` at {a.size}x{a.size} in headless chromium; medians of "
          f"{a.rounds} rounds (a warm-up round not counted), ms from launch\n")
    print("| scene | listening | first image | first full frame |")
    print("|---|---:|---:|---:|")
    for scene in a.scenes:
        rows = got[scene]
        med = [statistics.median(r[i] for r in rows) for i in range(3)]
        print(f"| {os.path.basename(scene)[:-5]} | {med[0]:.0f} | {med[1]:.0f} | {med[2]:.0f} |")


if __name__ == "__main__":
    main()
