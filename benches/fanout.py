#!/usr/bin/env python3
"""Readings ingestion with and without many WebSocket clients (issue 16, item 3).

Starts `tagsight serve` on a temporary database with an admin token, sets up one surveyed site
with one tagged object, then posts readings for that object as fast as one keep-alive client
can, first with no WebSocket client and then with CLIENTS clients open, each reading every
message in another process. Prints both rates and their ratio (the target is at least 80%).

    cargo build --release --bin tagsight
    python3 benches/fanout.py [--clients 1000] [--seconds 10] [--bin target/release/tagsight]
"""

import argparse
import asyncio
import base64
import datetime
import http.client
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import urllib.parse


def request(conn, token, method, path, body=None):
    headers = {"Authorization": f"Bearer {token}"}
    data = None
    if body is not None:
        data = json.dumps(body)
        headers["Content-Type"] = "application/json"
    conn.request(method, path, body=data, headers=headers)
    response = conn.getresponse()
    text = response.read()
    if response.status >= 300:
        raise RuntimeError(f"{method} {path}: {response.status} {text[:300]!r}")
    return json.loads(text) if text and response.getheader("Content-Type", "").startswith("application/json") else text


def set_up(port, token):
    conn = http.client.HTTPConnection("127.0.0.1", port)
    site = request(conn, token, "POST", "/api/v1/sites", {"name": "bench", "width_m": 4.0, "length_m": 3.0})["id"]
    for name, x in (("r1", 0.0), ("r2", 4.0)):
        request(conn, token, "POST", f"/api/v1/sites/{site}/readers", {"name": name, "x": x, "y": 0.0, "z": 1.0})
    for x, y, r1, r2 in ((0.0, 0.0, -40.0, -80.0), (2.0, 0.0, -60.0, -60.0), (0.0, 2.0, -60.0, -85.0), (2.0, 2.0, -70.0, -70.0)):
        request(conn, token, "POST", f"/api/v1/sites/{site}/fingerprints", {"x": x, "y": y, "rssi": {"r1": r1, "r2": r2}})
    request(conn, token, "POST", f"/api/v1/sites/{site}/objects", {"name": "guitar", "tags": ["E1"], "width_m": 0.4, "height_m": 1.0})
    conn.close()
    return site


class SiteClock:
    """Readings stamped 100 ms apart from three hours ago: the site's 1 s windows close every
    10 posts, and the object changes corner with each window, so every window is a location
    event (about a tenth of the posts), more than the stream rate lets through."""

    STEP_MS = 100

    def __init__(self):
        self.ms = int(time.time() * 1000) - 3 * 3600 * 1000
        self.posts = 0

    def next(self):
        self.ms += self.STEP_MS
        self.posts += 1
        stamp = datetime.datetime.fromtimestamp(self.ms / 1000, tz=datetime.timezone.utc)
        corner = ((-40.0, -80.0), (-70.0, -70.0))[(self.posts // 10) % 2]
        return stamp.isoformat(timespec="milliseconds"), corner


def post_readings(port, token, site, seconds, clock):
    """Requests/s one keep-alive client sustains."""
    conn = http.client.HTTPConnection("127.0.0.1", port)
    path = f"/api/v1/sites/{site}/readings"
    done = 0
    started = time.perf_counter()
    deadline = started + seconds
    while time.perf_counter() < deadline:
        stamp, (r1, r2) = clock.next()
        request(conn, token, "POST", path, {"readings": [
            {"epc": "E1", "reader": "r1", "rssi_dbm": r1, "timestamp": stamp},
            {"epc": "E1", "reader": "r2", "rssi_dbm": r2, "timestamp": stamp},
        ]})
        done += 1
    elapsed = time.perf_counter() - started
    conn.close()
    return done / elapsed


def cpu_seconds(pid):
    """The server's user + system CPU time so far: what a phase cost it, whatever else runs."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def metrics(port, token):
    conn = http.client.HTTPConnection("127.0.0.1", port)
    text = request(conn, token, "GET", "/metrics").decode()
    conn.close()
    values = {}
    for line in text.splitlines():
        match = re.match(r"^(tagsight_stream_\w+) (\d+)$", line)
        if match:
            values[match.group(1)] = int(match.group(2))
    return values


class StreamClient(asyncio.Protocol):
    """One WebSocket client that reads every message: a raw handshake, then frame headers are
    parsed just far enough to count messages, so 1000 of them fit in one Python process."""

    def __init__(self, request, counts, opened):
        self.request, self.counts, self.opened = request, counts, opened
        self.buffer = b""
        self.upgraded = False

    def connection_made(self, transport):
        transport.write(self.request)

    def data_received(self, data):
        self.buffer += data
        if not self.upgraded:
            head, sep, rest = self.buffer.partition(b"\r\n\r\n")
            if not sep:
                return
            if not head.startswith(b"HTTP/1.1 101"):
                self.opened.set_exception(RuntimeError(head.split(b"\r\n")[0].decode()))
                return
            self.upgraded, self.buffer = True, rest
            self.opened.set_result(None)
        buffer, at = self.buffer, 0
        while len(buffer) - at >= 2:
            length, start = buffer[at + 1] & 0x7F, at + 2
            if length == 126:
                if len(buffer) - at < 4:
                    break
                length, start = int.from_bytes(buffer[at + 2:at + 4], "big"), at + 4
            elif length == 127:
                if len(buffer) - at < 10:
                    break
                length, start = int.from_bytes(buffer[at + 2:at + 10], "big"), at + 10
            if len(buffer) < start + length:
                break
            if buffer[at] & 0x0F == 1:
                self.counts[0] += 1
            at = start + length
        self.buffer = buffer[at:]


async def clients_main(url, count):
    """The other process: opens `count` streams, reads everything, prints counts on SIGTERM."""
    parsed = urllib.parse.urlsplit(url)
    path = parsed.path + ("?" + parsed.query if parsed.query else "")
    key = base64.b64encode(os.urandom(16)).decode()
    request = (f"GET {path} HTTP/1.1\r\nHost: {parsed.netloc}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode()
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    loop.add_signal_handler(signal.SIGTERM, stop.set)
    counts = [0]
    for start in range(0, count, 50):
        opened = [loop.create_future() for _ in range(start, min(count, start + 50))]
        for future in opened:
            await loop.create_connection(lambda f=future: StreamClient(request, counts, f),
                                         parsed.hostname, parsed.port)
        await asyncio.gather(*opened)
    print(f"ready {count}", flush=True)
    await stop.wait()
    print(f"received {counts[0]}", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default="target/release/tagsight")
    parser.add_argument("--clients", type=int, default=1000)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--stream-rate-hz", type=float, default=None, help="the server's --stream-rate-hz (its default if unset)")
    parser.add_argument("--clients-only", nargs=2, metavar=("URL", "COUNT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.clients_only:
        asyncio.run(clients_main(args.clients_only[0], int(args.clients_only[1])))
        return

    with tempfile.TemporaryDirectory() as tmp:
        db = os.path.join(tmp, "bench.db")
        created = subprocess.run([args.bin, "token", "create", "--database", db, "--role", "admin", "--name", "bench"],
                                 check=True, capture_output=True, text=True)
        token = created.stdout.strip().splitlines()[-1]
        serve = [args.bin, "serve", "--bind", "127.0.0.1:0", "--database", db,
                 "--max-streams", str(args.clients + 10), "--max-streams-per-address", str(args.clients + 10),
                 "--rate-per-address", "0", "--rate-per-token", "0"]
        if args.stream_rate_hz is not None:
            serve += ["--stream-rate-hz", str(args.stream_rate_hz)]
        env = dict(os.environ, RUST_LOG="warn")
        server = subprocess.Popen(serve, stdout=subprocess.PIPE, text=True, env=env)
        try:
            line = server.stdout.readline()
            port = int(re.search(r":(\d+)\s*$", line).group(1))
            site = set_up(port, token)
            clock = SiteClock()
            post_readings(port, token, site, 2.0, clock)  # warm up
            cpu = cpu_seconds(server.pid)
            alone = post_readings(port, token, site, args.seconds, clock)
            alone_cpu = (cpu_seconds(server.pid) - cpu) / (alone * args.seconds) * 1000
            print(f"readings ingestion, 0 clients:    {alone:8.1f} requests/s, "
                  f"server CPU {alone_cpu:.3f} ms/request", flush=True)

            url = f"ws://127.0.0.1:{port}/api/v1/sites/{site}/stream?access_token={token}"
            clients = subprocess.Popen([sys.executable, __file__, "--clients-only", url, str(args.clients)],
                                       stdout=subprocess.PIPE, text=True)
            ready = clients.stdout.readline().strip()
            if ready != f"ready {args.clients}":
                raise RuntimeError(f"the clients did not all connect: {ready!r}")
            before = metrics(port, token)
            cpu = cpu_seconds(server.pid)
            crowded = post_readings(port, token, site, args.seconds, clock)
            crowded_cpu = (cpu_seconds(server.pid) - cpu) / (crowded * args.seconds) * 1000
            after = metrics(port, token)
            clients.send_signal(signal.SIGTERM)
            received = clients.stdout.readline().strip()
            clients.wait(timeout=30)
            print(f"readings ingestion, {args.clients} clients: {crowded:8.1f} requests/s, "
                  f"server CPU {crowded_cpu:.3f} ms/request", flush=True)
            print(f"ratio: {100.0 * crowded / alone:.1f}% (target >= 80%)")
            sent = after.get("tagsight_stream_sent_events_total", 0) - before.get("tagsight_stream_sent_events_total", 0)
            skipped = after.get("tagsight_stream_skipped_events_total", 0) - before.get("tagsight_stream_skipped_events_total", 0)
            per_client = sent / args.clients / args.seconds
            published = (sent + skipped) / args.clients / args.seconds
            print(f"location events published: about {published:.0f}/s; sent to each client: "
                  f"{per_client:.1f}/s ({sent} in all), conflated away: {skipped}; clients {received}")
        finally:
            server.send_signal(signal.SIGTERM)
            server.wait(timeout=30)


if __name__ == "__main__":
    main()
