"""The viewer's interaction latency, measured in a real browser (docs/performance.md, "volcast
view"): `volcast view` of a scene, the page in Debian's chromium headless at SIZE x SIZE, a drag
of DRAG seconds (a move every 16 ms, as a mouse at 60 Hz), then the rest until the frames
converge. Prints one Markdown row: the drafts shown a second while dragging, their input-to-
display latency (median and 90th percentile: from sending the view to drawing its frame), the
drafts' median width, the full frame's latency after release, the time from release to the
last pass, and the passes drawn.

Usage: python3 bench/view_latency.py VOLCAST_CLI [SCENE] [--size 512] [--drag 10] [--label NAME]
"""
import argparse
import subprocess
import time

import numpy as np
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains


def main():
    p = argparse.ArgumentParser()
    p.add_argument("cli")
    p.add_argument("scene", nargs="?")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--drag", type=float, default=10)
    p.add_argument("--label", default="")
    a = p.parse_args()
    proc = subprocess.Popen([a.cli, "view", "--no-open", "--port", "0"] + ([a.scene] if a.scene else []),
                            stdout=subprocess.PIPE, text=True)
    url = proc.stdout.readline().strip()
    o = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1200,900"):
        o.add_argument(arg)
    o.binary_location = "/usr/bin/chromium"
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    try:
        d.get(f"{url}&size={a.size}")
        stats = lambda: d.execute_script("return window.volcastStats")
        end = time.time() + 300
        while not (stats() and stats()["converged"]) and time.time() < end:
            time.sleep(0.2)
        first = stats()
        view = d.find_element("id", "view")
        moves = int(a.drag * 1000 / 16)
        chain = ActionChains(d, duration=0).move_to_element(view).click_and_hold()
        for i in range(moves):
            chain = chain.move_by_offset(1 if (i // 200) % 2 == 0 else -1, 0).pause(0.016)
        start = d.execute_script("return performance.now()")
        chain.release().perform()
        released = d.execute_script("return performance.now()")
        end = time.time() + 300
        while time.time() < end:
            s = stats()
            if s["converged"] and s["frames"] > first["frames"]:
                break
            time.sleep(0.2)
        s = stats()
        done = d.execute_script("return performance.now()")
        drafts = [t for t, kind in s["times"] if kind == "draft" and start <= t <= released]
        passes = len([t for t, kind in s["times"] if kind == "refine" and t > released])
        widths = d.execute_script("return window.volcastStats.draftWidths")[len(first.get("draftWidths", [])):]
        lat = np.array(s["latencies"]["draft"][len(first["latencies"]["draft"]):])
        full_lat = s["latencies"]["full"][-1]
        converge_ms = max(t for t, kind in s["times"]) - released
        print(f"| {a.label or (a.scene or 'paper scene')} | {a.size}x{a.size} | {s['last']['device']} | "
              f"{len(drafts) / ((released - start) / 1000):.1f} | {np.median(lat):.0f} | {np.percentile(lat, 90):.0f} | "
              f"{int(np.median(widths))} | {full_lat:.0f} | {converge_ms:.0f} | {passes} |")
    finally:
        d.quit()
        proc.terminate()
        proc.wait(10)


if __name__ == "__main__":
    main()
