"""A meshcat server that listens on 127.0.0.1 only, run as its own process.

meshcat's own server binds its ZeroMQ socket to 127.0.0.1 but its web server
to every interface; this one binds both to the loopback address. Run it as
``python -m pneuvib.viewer.loopback_meshcat_server``; it prints its
``zmq_url=`` and ``web_url=`` lines like meshcat's server.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass

LOOPBACK = "127.0.0.1"


def _bridge_class():
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge with its web server bound to the loopback address."""

        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=LOOPBACK, **kwargs)
            return app

    return LoopbackBridge


@dataclass
class LoopbackServer:
    """A running loopback meshcat server process.

    Attributes:
        process: The server process (its own session, so Ctrl-C in a
            notebook does not kill it; :meth:`stop` does).
        zmq_url: Where the visualizer sends commands.
        web_url: Where a browser opens the viewer.
    """

    process: subprocess.Popen
    zmq_url: str
    web_url: str

    @classmethod
    def start(cls) -> "LoopbackServer":
        """Start a server process and wait for its addresses."""
        process = subprocess.Popen(
            [sys.executable, "-u", "-m", __name__],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            text=True,
        )
        urls = {}
        while len(urls) < 2:
            line = process.stdout.readline()
            if not line:
                process.wait()
                raise RuntimeError(f"the meshcat server exited with code {process.returncode} before it started")
            key, sep, value = line.strip().partition("=")
            if sep and key in ("zmq_url", "web_url"):
                urls[key] = value
        return cls(process=process, **urls)

    def stop(self) -> None:
        """Stop the server process and reap it."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()


def main() -> None:
    """Serve until killed."""
    bridge = _bridge_class()(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
