"""Headless Chromium driven over the DevTools protocol: open pages, collect console errors and network requests,
take screenshots (the site's tests; tests/browser.py renders single pages without the protocol).

Chromium listens on 127.0.0.1 only (a port the OS picks), resolves every host name to nothing (no page can reach the
network) and is stopped when the session closes. Needs websocket-client (the test extra).
"""

from __future__ import annotations

import base64
import json
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

import browser


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class PageReport:
    """What a page did: ``errors`` (console errors, uncaught exceptions, failed loads), ``remote`` (requests that
    were not file:, data:, blob: or about:), ``broken_images`` (img elements that did not load)."""

    url: str
    errors: list[str] = field(default_factory=list)
    remote: list[str] = field(default_factory=list)
    broken_images: list[str] = field(default_factory=list)


class Chromium:
    """One headless Chromium with one page, driven over the DevTools protocol (use as a context manager)."""

    def __init__(self, size=(1280, 900)) -> None:
        import websocket  # websocket-client

        self._ws_module = websocket
        chromium = browser.find_chromium()
        if chromium is None:
            raise FileNotFoundError("Chromium not found (tried chromium, chromium-browser on PATH)")
        self.port = _free_port()
        self.profile = tempfile.mkdtemp(prefix="phantom-cdp-")
        flags = [f for f in browser.chromium_flags(self.profile, 0, size) if not f.startswith("--virtual-time")]
        self.proc = subprocess.Popen([chromium, *flags, f"--remote-debugging-port={self.port}",
                                      "--remote-debugging-address=127.0.0.1", "about:blank"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        page = None
        for _ in range(300):
            try:
                targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json", timeout=2))
                page = next(t for t in targets if t["type"] == "page")
                break
            except Exception:  # noqa: BLE001 - not listening yet
                time.sleep(0.1)
        if page is None:
            self.close()
            raise RuntimeError("Chromium's DevTools endpoint did not come up")
        self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=60, suppress_origin=True)
        self._id = 0
        self.events: list[dict] = []
        for domain in ("Network", "Log", "Runtime", "Page"):
            self.call(f"{domain}.enable")

    def call(self, method: str, **params):
        self._id += 1
        me = self._id
        self.ws.send(json.dumps({"id": me, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == me:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def pump(self, seconds: float) -> None:
        end = time.time() + seconds
        self.ws.settimeout(0.1)
        try:
            while time.time() < end:
                try:
                    self.events.append(json.loads(self.ws.recv()))
                except self._ws_module.WebSocketTimeoutException:
                    pass
        finally:
            self.ws.settimeout(60)

    def open(self, url: str, settle: float = 0.5, timeout: float = 30.0) -> PageReport:
        """Navigate to ``url``, wait for its load event and ``settle`` seconds more; what the page did."""
        self.events.clear()
        self.call("Page.navigate", url=url)
        end = time.time() + timeout
        while time.time() < end and not any(e.get("method") == "Page.loadEventFired" for e in self.events):
            self.pump(0.1)
        self.pump(settle)
        report = PageReport(url)
        for ev in self.events:
            m, p = ev.get("method"), ev.get("params", {})
            if m == "Network.requestWillBeSent":
                u = p["request"]["url"]
                if not u.startswith(("file:", "data:", "blob:", "about:")):
                    report.remote.append(u)
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                report.errors.append("console: " + " ".join(str(a.get("value", a.get("description", "")))
                                                            for a in p.get("args", [])))
            elif m == "Runtime.exceptionThrown":
                d = p["exceptionDetails"]
                report.errors.append("exception: " + d.get("exception", {}).get("description", d.get("text", "")))
            elif m == "Log.entryAdded" and p["entry"]["level"] == "error":
                report.errors.append(f"log: {p['entry']['text']} {p['entry'].get('url', '')}")
        report.broken_images = self.evaluate(
            "[...document.images].filter(i => !(i.complete && i.naturalWidth)).map(i => i.src)")
        return report

    def evaluate(self, expression: str):
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def screenshot(self, path: Path, clip: dict | None = None) -> Path:
        params = {"format": "png"}
        if clip is not None:
            params["clip"] = {**clip, "scale": 1}
        Path(path).write_bytes(base64.b64decode(self.call("Page.captureScreenshot", **params)["data"]))
        return Path(path)

    def close(self) -> None:
        try:
            ws = getattr(self, "ws", None)
            if ws is not None:
                ws.close()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> "Chromium":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
