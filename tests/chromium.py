"""Headless Chromium driven over the DevTools protocol (loopback only): open a page, await a
JavaScript promise, return its value. Used to check that report clips load and play."""

import json
import re
import shutil
import subprocess
import time
import urllib.request

from websockets.sync.client import connect

AVAILABLE = shutil.which("chromium") is not None


def evaluate(url: str, expression: str, profile, timeout: float = 90.0):
    """The JSON value of the promise ``expression`` evaluated in the page at ``url``."""
    process = subprocess.Popen(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-port=0",
         "--remote-debugging-address=127.0.0.1", f"--user-data-dir={profile}",
         "--autoplay-policy=no-user-gesture-required", url],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        port, deadline = None, time.monotonic() + timeout
        while port is None and time.monotonic() < deadline:
            line = process.stderr.readline()
            found = re.search(r"ws://127\.0\.0\.1:(\d+)/", line)
            port = found and int(found.group(1))
        assert port, "chromium did not open its DevTools port"
        pages = []
        while not pages and time.monotonic() < deadline:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
                pages = [t for t in json.load(r) if t["type"] == "page"]
            time.sleep(0.2)
        with connect(pages[0]["webSocketDebuggerUrl"], max_size=None,
                     open_timeout=timeout) as socket:
            socket.send(json.dumps({"id": 1, "method": "Runtime.evaluate", "params": {
                "expression": expression, "awaitPromise": True, "returnByValue": True}}))
            while True:
                message = json.loads(socket.recv(timeout=timeout))
                if message.get("id") == 1:
                    result = message["result"]
                    assert "exceptionDetails" not in result, result
                    return result["result"]["value"]
    finally:
        process.kill()
        process.wait(timeout=30)
