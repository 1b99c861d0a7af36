#!/usr/bin/env python3
"""Runs an exported natlab web study (natlab export web) in headless chromium, end to end.

Serves SITE on 127.0.0.1 (an ephemeral port) with a POST handler at /save that stores each
participant's data as DATA/<X-Natlab-File>, starts chromium headless with its DevTools port, opens
one window per participant with jsPsych's simulation mode (?simulate=visual: the videos really
play) and waits until every participant's data has arrived. With --screenshot FILE, the first
participant waits on its first main trial's rating screen (sim_hold=1) until the window has been
captured as a PNG. Prints a JSON summary on stdout; exit status 0 when every participant finished
and saved, 1 otherwise. Standard library only (a minimal DevTools websocket client below).

Used by tests/web/web_export_test.cpp; by hand:
    tests/web/run_browser.py --site SITE --data DATA --participants p1,p2 [--mode visual] [--query 'sim_rate=8']
"""
import argparse
import base64
import http.server
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse
import urllib.request


class DevTools:
    """The Chrome DevTools protocol over one websocket (text frames, no extensions)."""

    def __init__(self, ws_url):
        u = urllib.parse.urlparse(ws_url)
        self.sock = socket.create_connection((u.hostname, u.port), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET {u.path} HTTP/1.1\r\nHost: {u.hostname}:{u.port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("DevTools closed the connection during the handshake")
            head += chunk
        head, self.buf = head.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError("DevTools refused the websocket: " + head.decode(errors="replace"))
        self.next_id = 0

    def _send(self, payload, opcode=0x1):
        header = bytearray([0x80 | opcode])
        n = len(payload)
        if n < 126:
            header.append(0x80 | n)
        elif n < 65536:
            header.append(0x80 | 126)
            header += struct.pack(">H", n)
        else:
            header.append(0x80 | 127)
            header += struct.pack(">Q", n)
        mask = os.urandom(4)
        header += mask
        masked = bytes(b ^ mask[i & 3] for i, b in enumerate(payload))
        self.sock.sendall(bytes(header) + masked)

    def _need(self, k):
        while len(self.buf) < k:
            chunk = self.sock.recv(1 << 16)
            if not chunk:
                raise RuntimeError("DevTools closed the connection")
            self.buf += chunk
        out, self.buf = self.buf[:k], self.buf[k:]
        return out

    def _message(self):
        data = b""
        while True:
            b0, b1 = self._need(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._need(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._need(8))[0]
            payload = self._need(n)
            opcode = b0 & 0x0F
            if opcode == 0x9:  # ping
                self._send(payload, 0xA)
                continue
            if opcode == 0x8:
                raise RuntimeError("DevTools closed the websocket")
            data += payload
            if b0 & 0x80:
                return json.loads(data)

    def call(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        self._send(json.dumps(msg).encode())
        while True:
            m = self._message()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})

    def evaluate(self, session, expression):
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session)
        if "exceptionDetails" in r:
            return None
        return r.get("result", {}).get("value")


def serve(site, data_dir, jatos_stub=None):
    received = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *a, **kw):
            super().__init__(*a, directory=site, **kw)

        def log_message(self, *a):
            pass

        def do_GET(self):
            if jatos_stub and urllib.parse.urlparse(self.path).path == "/jatos.js":
                body = open(jatos_stub, "rb").read()
                self.send_response(200)
                self.send_header("Content-Type", "text/javascript")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
                return
            super().do_GET()

        def do_POST(self):
            if urllib.parse.urlparse(self.path).path != "/save":
                self.send_error(404)
                return
            body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
            name = os.path.basename(self.headers.get("X-Natlab-File", "") or f"data-{len(received)}.json")
            with open(os.path.join(data_dir, name), "wb") as f:
                f.write(body)
            received.append(name)
            self.send_response(200)
            self.send_header("Content-Length", "0")
            self.end_headers()

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, received


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--site", required=True)
    ap.add_argument("--data", required=True, help="folder for the participants' data files")
    ap.add_argument("--participants", required=True, help="comma-separated participant IDs")
    ap.add_argument("--mode", default="visual", choices=["visual", "data-only"])
    ap.add_argument("--query", default="", help="more URL parameters, e.g. sim_rate=8&sim_rt=100")
    ap.add_argument("--screenshot", default="", help="PNG of the first participant's first rating screen")
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--timeout", type=float, default=120)
    ap.add_argument("--jatos-stub", default="", help="serve this file as /jatos.js (a JATOS site without JATOS)")
    ap.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser") or "chromium")
    a = ap.parse_args()
    width, height = (int(v) for v in a.size.split("x"))
    os.makedirs(a.data, exist_ok=True)
    server, received = serve(a.site, a.data, a.jatos_stub or None)
    port = server.server_address[1]
    profile = tempfile.mkdtemp(prefix="natlab-chromium-")
    log = open(os.path.join(profile, "chromium.log"), "w")
    browser = subprocess.Popen(
        [a.chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--no-default-browser-check",
         "--disable-background-timer-throttling", "--disable-renderer-backgrounding", "--disable-backgrounding-occluded-windows",
         "--autoplay-policy=no-user-gesture-required", "--mute-audio", f"--window-size={width},{height}",
         "--hide-scrollbars", f"--user-data-dir={profile}", "--remote-debugging-port=0", "about:blank"],
        stdout=log, stderr=subprocess.STDOUT)
    summary = {"participants": {}, "screenshot": None, "port": port}
    ok = False
    try:
        active = os.path.join(profile, "DevToolsActivePort")
        deadline = time.time() + 30
        while not os.path.exists(active) or len(open(active).read().split("\n")) < 2:
            if time.time() > deadline or browser.poll() is not None:
                raise RuntimeError("chromium did not start (see " + log.name + ")")
            time.sleep(0.05)
        dport, dpath = open(active).read().split("\n")[:2]
        dt = DevTools(f"ws://127.0.0.1:{dport}{dpath}")
        ids = [p for p in a.participants.split(",") if p]
        sessions = {}
        start = time.time()
        for i, p in enumerate(ids):
            q = f"participant={urllib.parse.quote(p)}&simulate={a.mode}"
            if a.query:
                q += "&" + a.query
            if i == 0 and a.screenshot:
                q += "&sim_hold=1"
            url = f"http://127.0.0.1:{port}/index.html?{q}"
            target = dt.call("Target.createTarget", {"url": "about:blank", "width": width, "height": height, "newWindow": True})["targetId"]
            session = dt.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
            # The page's viewport exactly WIDTHxHEIGHT, whatever the headless window's frame takes.
            dt.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session)
            dt.call("Page.navigate", {"url": url}, session)
            sessions[p] = session
            summary["participants"][p] = {"url": url}
        done = set()
        deadline = start + a.timeout
        while len(done) < len(ids) and time.time() < deadline:
            if a.screenshot and summary["screenshot"] is None and dt.evaluate(sessions[ids[0]], "window.natlabHeld === true"):
                time.sleep(0.3)  # the scale is drawn on the frame after natlabHeld
                shot = dt.call("Page.captureScreenshot", {"format": "png"}, sessions[ids[0]])
                with open(a.screenshot, "wb") as f:
                    f.write(base64.b64decode(shot["data"]))
                summary["screenshot"] = a.screenshot
                dt.evaluate(sessions[ids[0]], "window.natlabRelease()")
            for p in ids:
                if p in done:
                    continue
                state = dt.evaluate(sessions[p], "document.documentElement.getAttribute('data-natlab-finished')")
                if state:
                    done.add(p)
                    summary["participants"][p]["finished"] = state
                    summary["participants"][p]["seconds"] = round(time.time() - start, 1)
            time.sleep(0.1)
        if a.jatos_stub:  # the study run's end, half a second after the end screen
            for p in done:
                ended = None
                for _ in range(50):
                    ended = dt.evaluate(sessions[p], "document.documentElement.getAttribute('data-jatos-ended')")
                    if ended:
                        break
                    time.sleep(0.1)
                summary["participants"][p]["jatos_ended"] = ended
        for p in ids:
            text = dt.evaluate(sessions[p], "document.body ? document.body.innerText.slice(0, 500) : ''")
            summary["participants"][p]["page"] = text
        summary["received"] = sorted(received)
        summary["seconds"] = round(time.time() - start, 1)
        ok = len(done) == len(ids) and all(summary["participants"][p].get("finished") == "saved" for p in ids)
        ok = ok and (not a.screenshot or summary["screenshot"] is not None)
    except Exception as e:  # reported in the summary, exit status 1
        summary["error"] = str(e)
    finally:
        browser.terminate()
        try:
            browser.wait(10)
        except subprocess.TimeoutExpired:
            browser.kill()
        server.shutdown()
        log.close()
        if not ok:
            try:
                summary["chromium_log"] = open(log.name).read()[-3000:]
            except OSError:
                pass
        shutil.rmtree(profile, ignore_errors=True)
    print(json.dumps(summary, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
