#!/usr/bin/env python3
"""What each hostile input of issue 19 costs before volcast refuses it: wall time and peak
resident memory of one `volcast` run per input (issue 19's "done when": under a second and
100 MB each). Builds the inputs in a scratch directory, runs each through the CLI with
getrusage on the child, and writes a Markdown table. The last rows end OpenCL renders by
SIGTERM and SIGINT and count the temporaries left behind.

    bench/fault_costs.py BUILD [--out bench/results/fault_costs.md]
"""
import argparse
import gzip
import json
import os
import resource
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

SCENE = {"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
         "camera": {"width": 20, "height": 10}}


def nifti_header(n):
    """A NIfTI-1 header (and 4 extension bytes) for n^3 uint8 voxels at vox_offset 352."""
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, n, n, n, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 2, 8)  # datatype uint8, bitpix 8
    struct.pack_into("<4f", h, 76, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, 352.0)
    h[344:348] = b"n+1\0"
    return bytes(h)


def cpu_name():
    with open("/proc/cpuinfo") as f:
        return next((l.split(":", 1)[1].strip() for l in f if l.startswith("model name")), "unknown")


def make_inputs(d, volcast):
    scene = os.path.join(d, "s.json")
    with open(scene, "w") as f:
        json.dump(SCENE, f)
    cases = []
    # A gzip bomb: 4^3 voxels declared, 512 MiB of zeros after them, compressed to ~0.5 MB
    bomb = os.path.join(d, "bomb.nii.gz")
    with gzip.open(bomb, "wb", compresslevel=1) as f:
        f.write(nifti_header(4) + bytes(64))
        zeros = bytes(1 << 24)
        for _ in range(32):
            f.write(zeros)
    cases.append(("a .nii.gz of %d KB declaring 4^3 voxels, 512 MiB inflated" % (os.path.getsize(bomb) // 1024),
                  ["info", bomb]))
    # An EXR whose header claims 20000 x 20000 (the data window patched in a 4x4 file)
    small = os.path.join(d, "small.exr")
    subprocess.run([volcast, "render", "-q", scene, "--size", "4x4", "-o", small], check=True)
    data = bytearray(open(small, "rb").read())
    at = data.find(b"dataWindow\0box2i\0") + 17 + 4
    struct.pack_into("<ii", data, at + 8, 19999, 19999)
    big = os.path.join(d, "big.exr")
    open(big, "wb").write(data)
    cases.append(("an EXR of %d bytes claiming 20000 x 20000 pixels (diff, a 100 MB budget)" % len(data),
                  ["diff", big, small], {"VOLCAST_MAX_MEMORY_BYTES": str(100 * 1000 * 1000)}))
    cases.append(("the same EXR, the machine's budget (the pixel limit refuses it)", ["diff", big, small]))
    cases.append(("the same EXR as --depth-in", ["render", "-q", scene, "--depth-in", big, "-o", os.path.join(d, "d.exr")]))
    # 64 x 16000 (20 MB of image, within every limit) in the 4x4 file: its chunk table alone outgrows the file
    tall_data = bytearray(data)
    struct.pack_into("<ii", tall_data, at + 8, 63, 15999)
    tall = os.path.join(d, "tall.exr")
    open(tall, "wb").write(tall_data)
    cases.append(("an EXR of %d bytes claiming 64 x 16000 pixels in 1000 chunks (diff)" % len(tall_data),
                  ["diff", tall, small]))
    # A .nii.gz whose vox_offset claims 4 GiB (it buffered what it skipped: 35.8 s, 8.4 GB)
    far = os.path.join(d, "far.nii.gz")
    header = bytearray(nifti_header(4))
    struct.pack_into("<f", header, 108, 4294967296.0)
    with gzip.open(far, "wb") as f:
        f.write(bytes(header) + bytes(64))
    cases.append(("a .nii.gz of %d bytes whose vox_offset is 4 GiB" % os.path.getsize(far), ["info", far]))
    # 200 MiB of extension bytes really there (zeros), then the voxels: inflated and dropped
    ext = os.path.join(d, "ext.nii.gz")
    offset = 200 << 20
    struct.pack_into("<f", header, 108, float(offset))
    with gzip.open(ext, "wb", compresslevel=1) as f:
        f.write(bytes(header))
        left = offset - len(header)
        while left > 0:
            f.write(bytes(min(left, 1 << 24)))
            left -= min(left, 1 << 24)
        f.write(bytes(64))
    cases.append(("a .nii.gz of %d KB whose vox_offset is 200 MiB of real extension bytes (read)" %
                  (os.path.getsize(ext) // 1024), ["info", ext]))
    fifo = os.path.join(d, "fifo.json")
    os.mkfifo(fifo)
    cases.append(("a FIFO as the scene", ["render", "-q", fifo]))
    raw_fifo = os.path.join(d, "data.raw")
    os.mkfifo(raw_fifo)
    raw_scene = os.path.join(d, "raw.json")
    with open(raw_scene, "w") as f:
        json.dump({"volume": {"file": "data.raw", "dims": [4, 4, 4], "dtype": "uint8"}}, f)
    cases.append(("a FIFO as a raw data file", ["render", "-q", raw_scene]))
    dcm_fifo = os.path.join(d, "slice.dcm")
    os.mkfifo(dcm_fifo)
    cases.append(("a FIFO named .dcm (the DICOM sniffer)", ["info", dcm_fifo]))
    cases.append(("/dev/zero as the scene", ["render", "-q", "/dev/zero"]))
    huge = os.path.join(d, "huge.json")
    with open(huge, "w") as f:
        f.write("{" + " " * (64 << 20) + "}")
    cases.append(("a 64 MiB scene file", ["info", huge]))
    cases.append(("a 65536 x 4096 image (frame buffers counted)",
                  ["render", "-q", "--backend", "opencl", scene, "--size", "65536x4096", "-o", os.path.join(d, "x.exr")],
                  {"VOLCAST_MAX_MEMORY_BYTES": str(4 << 30)}))
    cases.append(("a 1200^3 generated volume under ulimit -v 1 GB",
                  ["render", "-q", "--backend", "scalar", "-"], None,
                  json.dumps({"volume": {"generator": "sphere", "dims": [1200, 1200, 1200], "dtype": "uint8"}}),
                  1 << 30))
    out_fifo = os.path.join(d, "out.exr")
    os.mkfifo(out_fifo)
    cases.append(("a FIFO as the output", ["render", "-q", scene, "-o", out_fifo]))
    sock = socket.socket(socket.AF_UNIX)
    sock_path = os.path.join(d, "sock.exr")
    sock.bind(sock_path)
    cases.append(("a socket as the output", ["render", "-q", scene, "-o", sock_path]))
    cases.append(("the scene as the output", ["render", "-q", scene, "-o", scene]))
    return cases, sock


def run(volcast, case):
    """One run under GNU time (Debian's `time`), which reports the child's own peak RSS."""
    label, args = case[0], case[1]
    env = dict(os.environ, **(case[2] or {})) if len(case) > 2 and case[2] else None
    stdin = case[3].encode() if len(case) > 3 else None
    limit = case[4] if len(case) > 4 else None

    def set_limit():
        if limit:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    with tempfile.NamedTemporaryFile("r") as report:
        p = subprocess.run(["/usr/bin/time", "-o", report.name, "-f", "%e %M", volcast] + args, input=stdin,
                           capture_output=True, env=env, timeout=120, preexec_fn=set_limit)
        wall, kb = report.read().split()[-2:]
    lines = p.stderr.decode(errors="replace").strip().splitlines()
    message = next((l for l in lines if l.startswith("volcast: error")), lines[-1] if lines else "")
    return label, p.returncode, float(wall), int(kb) / 1024.0, message


def signal_case(volcast, d, sig, args, ready, label, delay=0.0):
    """volcast started with `args` in `d` (holding an old output), `sig` sent `delay` seconds
    after ready(pid, output so far) says so: the wall time to the end, the time from the
    signal, the peak RSS, and what is left in the directory."""
    old = sorted(os.listdir(d))
    start = time.monotonic()
    p = subprocess.Popen([volcast] + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=d)
    os.set_blocking(p.stdout.fileno(), False)
    out = b""
    while not ready(p.pid, out.decode(errors="replace")) and time.monotonic() - start < 120:
        time.sleep(0.01)
        try:
            out += p.stdout.read() or b""
        except (BlockingIOError, TypeError):
            pass
    time.sleep(delay)
    sent = time.monotonic()
    os.kill(p.pid, sig)
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    end = time.monotonic()
    now = sorted(os.listdir(d))
    left = [n for n in now if ".tmp." in n]
    intact = all(open(os.path.join(d, n), "rb").read() == b"old" for n in old)
    message = "ended by %s %.3f s after it; %d temporaries left; the old output %s" % (
        signal.Signals(sig).name, end - sent, len(left), "intact" if intact else "CHANGED")
    return label, p.returncode, end - start, usage.ru_maxrss / 1024.0, message


def llvm_handlers(pid):
    """PoCL's LLVM catches SIGHUP (volcast does not): its handlers are in place"""
    with open("/proc/%d/status" % pid) as f:
        caught = next(l for l in f if l.startswith("SigCgt:")).split()[1]
    return int(caught, 16) & 1


def signal_cases(volcast, d):
    rows = []
    batch = os.path.join(d, "batch")
    os.mkdir(batch)
    open(os.path.join(batch, "b_0000.exr"), "w").write("old")
    rows.append(signal_case(volcast, batch, signal.SIGTERM,
                            ["render", "--backend", "opencl", "--size", "256x256", "--frames", "orbit:20", "-o", "b.exr",
                             "--png", "b.png"], lambda pid, out: "frame 0 of 20" in out,
                            "SIGTERM after frame 0 of an OpenCL batch of 20 frames with PNGs (40 outputs)"))
    one = os.path.join(d, "one")
    os.mkdir(one)
    open(os.path.join(one, "one.exr"), "w").write("old")
    rows.append(signal_case(volcast, one, signal.SIGINT,
                            ["render", "--backend", "opencl", "--size", "2048x2048", "-o", "one.exr"],
                            lambda pid, out: llvm_handlers(pid) and len(os.listdir(one)) == 2,
                            "SIGINT during an OpenCL 2048^2 render, 1 s after PoCL's handlers are installed", 1.0))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "fault_costs.md"))
    a = ap.parse_args()
    volcast = os.path.abspath(os.path.join(a.build, "apps", "volcast"))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=os.path.dirname(__file__)).stdout.strip()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        cases, sock = make_inputs(d, volcast)
        for case in cases:
            rows.append(run(volcast, case))
        sock.close()
        rows += signal_cases(volcast, d)
    lines = ["# What hostile inputs cost before volcast refuses them (issue 19)", "",
             "`bench/fault_costs.py %s` at %s: one `volcast` run per input under GNU time, its wall time and "
             "peak resident memory (the process's own, shared libraries included); the signal rows: the run until "
             "it ended, the exit as minus the signal. CPU: %s." % (a.build, commit, cpu_name()), "",
             "| input | exit | wall s | peak RSS MB | message |", "|---|---|---|---|---|"]
    for label, rc, wall, peak, message in rows:
        lines.append("| %s | %d | %.2f | %.1f | %s |" % (label, rc, wall, peak, message.replace("|", "\\|")[:220]))
    text = "\n".join(lines) + "\n"
    with open(a.out, "w") as f:
        f.write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
