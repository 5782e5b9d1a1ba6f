"""A batch of frames on a Dask cluster: `volcast render --frames SPEC`, split into shards.

    python3 -m volcast_batch SCENE.json --frames orbit:360 -o orbit.exr --workers 2
    python3 -m volcast_batch SCENE.json --frames iso_value:100:300:64 -o iso.exr --scheduler tcp://host:8786

Each Dask task runs one shard (`volcast render ... --frames SPEC --shard K/N`) of the batch in
a process of its own on a worker, so the frames are the ones a serial `volcast render
--frames SPEC` writes, bit for bit (the CLI sets every frame from the scene as loaded), with
the same EXR header and the same input checks. Without --scheduler the batch runs on a
`distributed.LocalCluster` of --workers processes on this machine; with one, on that
cluster, whose workers must reach the `volcast` executable and, at the same absolute paths,
the scene, the volume files and the output folder (a shared file system). The arguments
after `--` (--size 1024x1024, --backend scalar, --png P.png, ...) go to every `volcast
render`:

    python3 -m volcast_batch SCENE.json --frames orbit:36 -o o.exr -- --size 1024x1024 --png o.png

Each shard is one transaction (all its frames written or none); when a shard fails, the
others' frames stay, the script prints the failed shards' errors and exits 1. Rerun the
failed shards alone with `volcast render ... --shard K/N`.

Python: `render_batch(scene, frames, output, ...)` returns one ShardResult a shard.
"""
import argparse
import dataclasses
import os
import shutil
import subprocess
import sys
import uuid

__all__ = ["ShardResult", "find_volcast", "render_batch", "main"]


@dataclasses.dataclass
class ShardResult:
    shard: int        # K of K/N
    shards: int       # N
    returncode: int   # the volcast process's exit status
    log: str          # its standard error: a summary line a frame, or the error


def find_volcast(path=None):
    """The volcast executable: PATH if given, else $VOLCAST_CLI, else the build tree's
    (apps/volcast beside this file's python/ folder), else `volcast` on $PATH."""
    candidates = [path, os.environ.get("VOLCAST_CLI"),
                  os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "apps", "volcast"),
                  shutil.which("volcast")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    raise FileNotFoundError("volcast_batch: no volcast executable found (give --volcast PATH or set VOLCAST_CLI)")


def _run_shard(command, env_updates):
    """One shard, on a worker: the volcast process's exit status and standard error."""
    env = dict(os.environ)
    env.update(env_updates)
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    return done.returncode, done.stderr


def render_batch(scene, frames, output, *, client=None, scheduler=None, workers=2, tasks=None, volcast=None,
                 render_args=(), threads=None, progress=None):
    """Renders the batch FRAMES (`volcast render --frames`) of SCENE (a path, or None for the
    built-in scene) to OUTPUT's numbered files on a Dask cluster: CLIENT if given, else one
    at SCHEDULER, else a LocalCluster of WORKERS processes (one thread each). TASKS shards
    (default: the workers' count); THREADS, when given, caps each shard's CPU threads
    (PoCL's). PROGRESS(ShardResult) is called as each shard ends. Returns the ShardResults
    in shard order."""
    from distributed import Client, LocalCluster, as_completed

    exe = find_volcast(volcast)
    command = [exe, "render"]
    if scene is not None:
        command.append(scene if scene == "-" else os.path.abspath(scene))
    command += ["--frames", frames, "-o", os.path.abspath(output)]
    args = list(render_args)
    for i, a in enumerate(args[:-1]):  # the PNG's path too, as the workers see it
        if a == "--png":
            args[i + 1] = os.path.abspath(args[i + 1])
    command += args
    env = {}
    if threads is not None:
        env = {"POCL_CPU_MAX_CU_NUM": str(threads), "POCL_MAX_PTHREAD_COUNT": str(threads)}

    cluster = None
    own_client = client is None
    if own_client:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
    try:
        n = tasks or max(1, len(client.scheduler_info().get("workers", {})) or workers)
        batch = uuid.uuid4().hex[:8]
        futures = {client.submit(_run_shard, command + ["--shard", f"{k}/{n}"], env, pure=False,
                                 key=f"volcast-{batch}-shard-{k}-of-{n}"): k for k in range(n)}
        results = [None] * n
        for future in as_completed(futures):
            code, log = future.result()
            k = futures[future]
            results[k] = ShardResult(k, n, code, log)
            if progress:
                progress(results[k])
        return results
    finally:
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python3 -m volcast_batch",
        description="volcast render --frames SPEC on a Dask cluster, one shard a task; the arguments after -- "
                    "go to every volcast render")
    parser.add_argument("scene", nargs="?", help="scene JSON or volume file (default: the built-in paper scene)")
    parser.add_argument("--frames", required=True, help="orbit:N[:DEGREES], KEY:A:B:N, shift:A:B:N or time")
    parser.add_argument("-o", "--output", default="volcast.exr", help="frames to OUT_0000.exr, ... (default volcast.exr)")
    parser.add_argument("--scheduler", help="a Dask scheduler's address (default: a LocalCluster on this machine)")
    parser.add_argument("--workers", type=int, default=2, help="the LocalCluster's worker processes (default 2)")
    parser.add_argument("--tasks", type=int, help="shards (default: one a worker)")
    parser.add_argument("--threads", type=int, help="CPU threads a shard (PoCL's; default all)")
    parser.add_argument("--volcast", help="the volcast executable (default $VOLCAST_CLI, the build tree's, or PATH's)")
    argv = list(sys.argv[1:] if argv is None else argv)
    render_args = argv[argv.index("--") + 1:] if "--" in argv else []
    args = parser.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    for name in ("workers", "tasks", "threads"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name}: expected an integer >= 1, got {value}")

    def report(r):
        for line in r.log.splitlines():
            print(f"shard {r.shard}/{r.shards}: {line}", file=sys.stderr)

    try:
        results = render_batch(args.scene, args.frames, args.output, scheduler=args.scheduler, workers=args.workers,
                               tasks=args.tasks, volcast=args.volcast, render_args=render_args, threads=args.threads,
                               progress=report)
    except (FileNotFoundError, OSError) as e:
        print(f"volcast_batch: error: {e}", file=sys.stderr)
        return 1
    failed = [r for r in results if r.returncode != 0]
    if failed:
        print("volcast_batch: error: shard(s) " + ", ".join(f"{r.shard}/{r.shards}" for r in failed) +
              " failed (their errors above); the other shards' frames are written", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
