"""volcast view's guards at the door: at most so many connections, idle ones closed, the Host
and Origin the server answers, errors logged at a bounded rate, and the browser opened
without the token on its command line (engine/python/volcast_view.py uses them).
"""
import asyncio
import html
import ipaddress
import os
import resource
import shutil
import socket
import sys
import tempfile
import threading
import time
import webbrowser

MAX_CONNECTIONS = 64    # open at once (VOLCAST_VIEW_MAX_CONNECTIONS); a tab holds a few
IDLE_SECONDS = 10.0     # a connection with no request in progress (its headers not all read) closes
FD_RESERVE = 64         # file descriptors kept for the renderer, files and frames
BACKLOG = 32            # connections waiting to be accepted (asyncio accepts up to this many at once)


def env_number(name, default, kind=float, lowest=1):
    """The environment's `name` as a number of at least `lowest`, or `default`; SystemExit
    naming it when it is not one"""
    text = os.environ.get(name)
    if text is None:
        return default
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or not value >= lowest:
        raise SystemExit(f"volcast view: {name}: expected a number of at least {lowest}, got {text!r}")
    return value


class RateLimitedLog:
    """Lines to stderr, at most `burst` in each `period` seconds; then one line saying how
    many were left out (a flood of accept errors is a few lines, not megabytes)"""

    def __init__(self, period=10.0, burst=5, stream=None):
        self.period, self.burst, self.stream = period, burst, stream
        self.start, self.count, self.dropped = 0.0, 0, 0

    def __call__(self, line):
        now = time.monotonic()
        if now - self.start >= self.period:
            if self.dropped:
                self.write(f"volcast view: ({self.dropped} more such lines left out)")
            self.start, self.count, self.dropped = now, 0, 0
        if self.count < self.burst:
            self.count += 1
            self.write(line)
        else:
            self.dropped += 1

    def write(self, line):
        stream = self.stream or sys.stderr
        stream.write(line.rstrip("\n")[:2000] + "\n")
        stream.flush()


class Connection:
    __slots__ = ("transport", "busy", "idle_since")

    def __init__(self, transport):
        self.transport, self.busy, self.idle_since = transport, 0, time.monotonic()


class ConnectionGuard:
    """The server's protocol factory wrapped: at most `cap` connections open; at the cap a
    new one takes the place of the longest idle, or is closed when none is idle; a connection
    idle (no request in progress: the first request's headers not all read, or between
    keep-alive requests) for `idle_s` seconds is closed. request_started/ended mark requests
    (the middleware calls them; a WebSocket is one long request)."""

    def __init__(self, factory, cap, idle_s, log):
        self.factory, self.cap, self.idle_s, self.log = factory, cap, idle_s, log
        self.open = {}  # the aiohttp protocol -> Connection
        self.refused = 0
        self.task = None

    def __call__(self):
        return GuardedProtocol(self, self.factory())

    def admit(self, protocol, transport):
        if len(self.open) >= self.cap:
            idle = [(c.idle_since, p) for p, c in self.open.items() if c.busy == 0]
            if not idle:
                self.refused += 1
                self.log(f"volcast view: {self.cap} connections are open, all in use: one more refused "
                         "(VOLCAST_VIEW_MAX_CONNECTIONS sets the cap)")
                return False
            self.close(min(idle, key=lambda x: x[0])[1])
        self.open[protocol] = Connection(transport)
        return True

    def close(self, protocol):
        c = self.open.pop(protocol, None)
        if c is not None:
            c.transport.abort()

    def request_started(self, protocol):
        c = self.open.get(protocol)
        if c is not None:
            c.busy += 1

    def request_ended(self, protocol):
        c = self.open.get(protocol)
        if c is not None:
            c.busy -= 1
            c.idle_since = time.monotonic()

    async def sweep(self):
        """Closes the connections idle too long, every quarter of the idle time"""
        while True:
            await asyncio.sleep(min(1.0, self.idle_s / 4))
            now = time.monotonic()
            for p in [p for p, c in self.open.items() if c.busy == 0 and now - c.idle_since > self.idle_s]:
                self.close(p)


class GuardedProtocol(asyncio.Protocol):
    """aiohttp's protocol for one connection, admitted by the guard (asyncio calls these)"""

    def __init__(self, guard, inner):
        self.guard, self.inner, self.admitted = guard, inner, False

    def connection_made(self, transport):
        self.admitted = self.guard.admit(self.inner, transport)
        if not self.admitted:
            transport.abort()
            return
        self.inner.connection_made(transport)

    def connection_lost(self, exc):
        self.guard.open.pop(self.inner, None)
        if self.admitted:
            self.inner.connection_lost(exc)

    def data_received(self, data):
        if self.admitted:
            self.inner.data_received(data)

    def eof_received(self):
        return self.inner.eof_received() if self.admitted else None

    def pause_writing(self):
        self.inner.pause_writing()

    def resume_writing(self):
        self.inner.resume_writing()


def connection_cap(requested):
    """The cap on connections: as asked, but under the process's file limit (a connection is
    one file descriptor) less those open now, a backlog's worth (accepted before the guard
    closes any) and FD_RESERVE, so that accept() does not run out of them"""
    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft == resource.RLIM_INFINITY:
        return requested
    try:
        open_now = len(os.listdir("/proc/self/fd"))
    except OSError:
        open_now = 16
    return max(1, min(requested, soft - open_now - BACKLOG - FD_RESERVE))


def exception_logger(log):
    """An asyncio exception handler that logs one line a problem, at log's rate"""
    def handler(loop, context):
        e = context.get("exception")
        log(f"volcast view: {context.get('message', 'error')}" + (f": {type(e).__name__}: {e}" if e else ""))
    return handler


class Hosts:
    """The Host headers (and WebSocket Origins) this server answers: its own address and port,
    localhost for a loopback or wildcard address, and for a wildcard address any address
    literal or this machine's name; never another name (a DNS-rebinding page's)"""

    def __init__(self, host, port):
        self.port = port
        try:
            address = ipaddress.ip_address(host)
        except ValueError:
            address = None
        self.wildcard = address is not None and address.is_unspecified
        self.names = {host.lower()}
        if host == "localhost" or (address is not None and (address.is_loopback or address.is_unspecified)):
            self.names |= {"localhost", "127.0.0.1", "::1"}
        if self.wildcard:
            self.names |= {socket.gethostname().lower(), socket.getfqdn().lower()}

    def expected(self):
        shown = sorted(f"[{n}]:{self.port}" if ":" in n else f"{n}:{self.port}" for n in self.names)
        return ", ".join(shown) + (" or any address literal" if self.wildcard else "")

    def allows(self, hostport):
        """hostport: a Host header's value (host[:port], [v6]:port)"""
        if not hostport:
            return False
        hostport = hostport.strip().lower()
        if hostport.startswith("["):
            name, _, rest = hostport[1:].partition("]")
            port = rest[1:] if rest.startswith(":") else ("80" if not rest else None)
        else:
            name, _, port = hostport.rpartition(":") if ":" in hostport else (hostport, "", "80")
        if port != str(self.port):
            return False
        if name in self.names:
            return True
        if self.wildcard:
            try:
                ipaddress.ip_address(name)
                return True
            except ValueError:
                return False
        return False

    def allows_origin(self, origin):
        """A WebSocket's Origin: this server's own page (http://an allowed host)"""
        return origin.lower().startswith("http://") and self.allows(origin[len("http://"):].rstrip("/"))


class BrowserOpener:
    """Opens the page in a browser on its own thread (a BROWSER command that stays in the
    foreground does not hold the server), through a file readable by this user only (mode
    0600 in a 0700 directory) that sends the browser on to the URL: the token is on no
    command line, where another user's `ps` would read it"""

    def __init__(self, url):
        self.dir = tempfile.mkdtemp(prefix="volcast-view-")
        self.path = os.path.join(self.dir, "open.html")
        target = html.escape(url, quote=True)
        page = (f'<!doctype html><meta charset="utf-8"><meta http-equiv="refresh" content="0; url={target}">'
                f'<title>volcast view</title><a href="{target}">volcast view</a>\n')
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(page)
        self.thread = threading.Thread(target=self.open, name="volcast-view-browser", daemon=True)

    def start(self):
        self.thread.start()

    def open(self):
        try:
            webbrowser.open("file://" + self.path)
        except Exception as e:  # (no browser: the URL is on standard output)
            print(f"volcast view: could not start a browser: {e}", file=sys.stderr, flush=True)

    def remove(self):
        shutil.rmtree(self.dir, ignore_errors=True)
