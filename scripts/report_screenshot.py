#!/usr/bin/env python3
"""Full-page screenshot of a cabsweep report.html in headless Chromium.

Opens the page from disk with the network cut off, waits for it to load, and
fails (exit 1) on a console error, an uncaught exception, a resource that does not
load, or any request that is not of the file itself (a report must open offline).
Speaks the DevTools protocol over a WebSocket (websocket-client); no browser
automation framework.

usage: report_screenshot.py REPORT_HTML OUT_PNG [WIDTH]
"""

import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request

import websocket  # websocket-client


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("report-screenshot: no chromium on PATH (Debian: apt-get install chromium)")


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    page, out = os.path.abspath(sys.argv[1]), sys.argv[2]
    width = int(sys.argv[3]) if len(sys.argv) == 4 else 1280
    if not os.path.isfile(page):
        sys.exit(f"report-screenshot: no such file: {page}")
    profile = tempfile.mkdtemp(prefix="report-screenshot-")
    proc = subprocess.Popen(
        [chromium(), "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-extensions", "--disable-background-networking", "--mute-audio",
         f"--user-data-dir={profile}", "--remote-debugging-port=0", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        port = None
        deadline = time.time() + 60
        while port is None and time.time() < deadline:
            line = proc.stderr.readline()
            if not line and proc.poll() is not None:
                sys.exit("report-screenshot: chromium exited before it listened")
            m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
            if m:
                port = int(m.group(1))
        if port is None:
            sys.exit("report-screenshot: chromium did not start within 60 s")
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        ws_url = next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")
        ws = websocket.create_connection(ws_url, timeout=60, suppress_origin=True)
        problems = run(ws, "file://" + urllib.parse.quote(page), out, width)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(profile, ignore_errors=True)
    for p in problems:
        print(f"report-screenshot: {p}", file=sys.stderr)
    if problems:
        sys.exit(1)
    print(out)


def run(ws, url, out, width):
    ids = iter(range(1, 1 << 30))
    events = []

    def call(method, **params):
        i = next(ids)
        ws.send(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            msg = json.loads(ws.recv())
            if msg.get("id") == i:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            events.append(msg)

    def wait_for(method, seconds=60):
        deadline = time.time() + seconds
        while time.time() < deadline:
            for e in events:
                if e.get("method") == method:
                    return
            events.append(json.loads(ws.recv()))
        raise RuntimeError(f"no {method} within {seconds} s")

    for domain in ("Page", "Runtime", "Log", "Network"):
        call(f"{domain}.enable")
    # Offline: a request that leaves the machine fails, and is reported below.
    call("Network.emulateNetworkConditions", offline=True, latency=0,
         downloadThroughput=-1, uploadThroughput=-1)
    call("Emulation.setDeviceMetricsOverride", width=width, height=900,
         deviceScaleFactor=1, mobile=False)
    call("Page.navigate", url=url)
    wait_for("Page.loadEventFired")
    time.sleep(0.5)
    metrics = call("Page.getLayoutMetrics")
    size = metrics.get("cssContentSize") or metrics["contentSize"]
    height = int(size["height"]) + 1
    call("Emulation.setDeviceMetricsOverride", width=width, height=height,
         deviceScaleFactor=1, mobile=False)
    shot = call("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                clip={"x": 0, "y": 0, "width": width, "height": height, "scale": 1})
    with open(out, "wb") as f:
        f.write(base64.b64decode(shot["data"]))

    problems = []
    for e in events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
            problems.append(f"console {p['type']}: {text}")
        elif m == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            problems.append(f"exception: {d.get('exception', {}).get('description', d.get('text'))}")
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            problems.append(f"log error: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        elif m == "Network.requestWillBeSent":
            req = p.get("request", {}).get("url", "")
            if req != url and not req.startswith("data:"):
                problems.append(f"request beyond the file: {req}")
        elif m == "Network.loadingFailed":
            problems.append(f"failed to load: {p.get('errorText')}")
    return problems


if __name__ == "__main__":
    main()
