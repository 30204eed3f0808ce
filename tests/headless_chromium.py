"""Headless Debian chromium driven over the DevTools protocol, for the viewer tests.

Flags as verified on these machines (shared/notes/meshcat-in-a-headless-browser.md):
WebGL through SwiftShader, no background networking, a throw-away profile and HOME.
"""

from __future__ import annotations

import base64
import contextlib
import io
import itertools
import json
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1024,768",
    "--remote-debugging-port=0",
]


class HeadlessChromium:
    """One browser process; pages opened in it record every request they make."""

    def __init__(self):
        from websockets.sync.client import connect

        self.home = tempfile.mkdtemp(prefix="pneuvib-chromium-")
        env = dict(os.environ, HOME=self.home)
        self.process = subprocess.Popen(
            [CHROMIUM, *FLAGS, f"--user-data-dir={self.home}/profile", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            start_new_session=True,
        )
        address = None
        deadline = time.monotonic() + 60
        while address is None and time.monotonic() < deadline:
            line = self.process.stderr.readline()
            match = re.search(r"DevTools listening on (ws://\S+)", line)
            address = match.group(1) if match else None
            if not line and self.process.poll() is not None:
                break
        if address is None:
            self.close()
            raise RuntimeError("chromium did not start its DevTools endpoint")
        self._stack = contextlib.ExitStack()
        self.socket = self._stack.enter_context(connect(address, max_size=2**27, open_timeout=30))
        self.ids = itertools.count(1)
        self.events = []

    def command(self, method, session=None, **params):
        message = {"id": next(self.ids), "method": method, "params": params}
        if session:
            message["sessionId"] = session
        self.socket.send(json.dumps(message))
        while True:
            reply = json.loads(self.socket.recv(timeout=60))
            if reply.get("id") == message["id"]:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def open(self, url):
        """A new page at ``url``; returns its session id."""
        target = self.command("Target.createTarget", url="about:blank")["targetId"]
        session = self.command("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        self.command("Network.enable", session)
        self.command("Page.enable", session)
        self.command("Page.navigate", session, url=url)
        return session

    def wait(self, seconds):
        """Let pages run, collecting their events."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                self.events.append(json.loads(self.socket.recv(timeout=left)))
            except TimeoutError:
                break

    def screenshot(self, session) -> np.ndarray:
        """The page as an RGB array, shape (height, width, 3)."""
        from PIL import Image

        data = self.command("Page.captureScreenshot", session, format="png")["data"]
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB"))

    def requested_urls(self, session):
        """Every URL the page asked for."""
        return [
            event["params"]["request"]["url"]
            for event in self.events
            if event.get("method") == "Network.requestWillBeSent" and event.get("sessionId") == session
        ]

    def close(self):
        if getattr(self, "_stack", None) is not None:
            self._stack.close()
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        shutil.rmtree(self.home, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def colour_pixels(image: np.ndarray) -> dict:
    """How many pixels show each role's colour (by hue, so shading does not matter)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return {
        "platform": int(np.sum((b > 140) & (b - r > 90) & (b - g > 40))),
        "support": int(np.sum((g > 110) & (g - r > 50) & (g - b > 40))),
        "actuator": int(np.sum((r > 170) & (r - g > 50) & (g - b > 30))),
    }
