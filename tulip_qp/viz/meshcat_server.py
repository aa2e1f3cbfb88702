"""A meshcat server in this process: serves the viewer over HTTP and takes scene commands over ZMQ.

meshcat's own ``meshcat.Visualizer()`` starts its server in a subprocess on
the first free web port from 7000; :class:`MeshcatServer` runs meshcat's
``ZMQWebSocketBridge`` in a thread instead, so that the web port can be
chosen and a busy port is reported as :class:`PortInUseError` rather than
silently moved. Scenes are sent to it through a normal
``meshcat.Visualizer(zmq_url=server.zmq_url)``, i.e. over its real ZMQ socket.

Its viewer page (``/static/``) is the playback's page
(:func:`~tulip_qp.viz.meshcat_html.live_html`: labels, legend, controls,
traces, the sagittal camera fit) once :func:`send_scene` has sent a scene,
meshcat's plain viewer before; the viewer's script and files are meshcat's.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import socket
import threading
import time
from collections.abc import Sequence

import meshcat

from tulip_qp.simulation import RunLog
from tulip_qp.viz.meshcat_export import page_title
from tulip_qp.viz.meshcat_html import live_html
from tulip_qp.viz.meshcat_playback import PlaybackOptions, build_scene

DEFAULT_PORT = 7000


class PortInUseError(OSError):
    """The requested web or ZMQ port is taken; the message says which and what to do."""


def port_free(port: int, host: str = "127.0.0.1") -> bool:
    """True if a TCP server could listen on ``host:port`` and on all interfaces (as tornado does) now."""
    for address in (host, "0.0.0.0"):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind((address, port))
            except OSError:
                return False
    return True


class MeshcatServer:
    """meshcat's ZMQ/WebSocket bridge on ``host:port`` in a background thread.

    Attributes
    ----------
    web_url : str
        URL of the viewer page (``http://host:port/static/``).
    zmq_url : str
        ZMQ address that ``meshcat.Visualizer(zmq_url=...)`` connects to.
    """

    def __init__(self, port: int = DEFAULT_PORT, zmq_port: int | None = None, host: str = "127.0.0.1") -> None:
        for name, value in (("port", port), ("zmq_port", zmq_port)):
            if value is not None and not 1 <= int(value) <= 65535:
                raise ValueError(f"{name} must be between 1 and 65535, got {value}")
        self.host, self.port = host, port
        self.zmq_port = zmq_port if zmq_port is not None else _free_port(host)
        self.web_url = ""
        self.zmq_url = f"tcp://{host}:{self.zmq_port}"
        self._thread: threading.Thread | None = None
        self._loop = None
        self._bridge = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.page: str | None = None

    def start(self, timeout: float = 10.0) -> MeshcatServer:
        """Start serving; raises :class:`PortInUseError` if a port is taken."""
        for port, what in ((self.port, "web"), (self.zmq_port, "ZMQ")):
            if not port_free(port, self.host):
                raise PortInUseError(
                    f"{what} port {port} on {self.host} is already in use (another meshcat server?); "
                    "choose another with --port"
                )
        self._thread = threading.Thread(target=self._serve, name="meshcat-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise RuntimeError(f"meshcat server did not start within {timeout} s")
        if self._error is not None:
            raise PortInUseError(f"meshcat server could not listen on port {self.port}: {self._error}") from self._error
        return self

    def _serve(self) -> None:
        asyncio.set_event_loop(asyncio.new_event_loop())
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                self._bridge = _bridge_class()(self, zmq_url=self.zmq_url, host=self.host, port=self.port)
        except Exception as error:  # noqa: BLE001 - reported to the starting thread
            self._error = error
            self._ready.set()
            return
        self.web_url = self._bridge.web_url
        self._loop = self._bridge.ioloop
        self._ready.set()
        self._bridge.run()

    def visualizer(self) -> meshcat.Visualizer:
        """A client connected to this server over ZMQ."""
        with contextlib.redirect_stdout(io.StringIO()):
            return meshcat.Visualizer(zmq_url=self.zmq_url)

    def stop(self) -> None:
        """Stop the server and wait for its thread."""
        if self._loop is not None:
            self._loop.add_callback(self._loop.stop)
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._loop = None

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _bridge_class():
    """meshcat's bridge whose ``/static/`` is the server's :attr:`MeshcatServer.page` (imported when first served)."""
    import tornado.web
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
    )

    class PageHandler(tornado.web.RequestHandler):
        def initialize(self, server: MeshcatServer) -> None:
            self.server = server

        def get(self) -> None:
            self.set_header("Cache-Control", "no-store, no-cache, must-revalidate, max-age=0")
            if self.server.page is None:
                with open(f"{VIEWER_ROOT}/{VIEWER_HTML}", encoding="utf-8") as plain:
                    self.write(plain.read())
            else:
                self.write(self.server.page)

    class PlaybackBridge(ZMQWebSocketBridge):
        def __init__(self, server: MeshcatServer, **kwargs) -> None:
            self.server = server
            super().__init__(**kwargs)

        def make_app(self):
            return tornado.web.Application(
                [
                    (r"/static/", PageHandler, {"server": self.server}),
                    (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
                    (r"/", WebSocketHandler, {"bridge": self}),
                ]
            )

    return PlaybackBridge


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def send_scene(server: MeshcatServer, logs: Sequence[RunLog], options: PlaybackOptions | None = None) -> dict:
    """Draw ``logs`` on ``server`` through a ZMQ client and make its page the playback's; returns the summary."""
    summary = build_scene(server.visualizer(), logs, options)
    server.page = live_html(summary.page, page_title(logs))
    return summary.as_dict()


def serve(
    logs: Sequence[RunLog],
    port: int = DEFAULT_PORT,
    options: PlaybackOptions | None = None,
    announce=print,
    stop: threading.Event | None = None,
) -> dict:
    """Serve the playback of ``logs`` at ``http://127.0.0.1:port/static/`` until Ctrl-C (or ``stop`` is set).

    Parameters
    ----------
    logs
        Runs to show side by side.
    port
        Web port of the viewer.
    options
        Playback settings.
    announce
        Called with the scene summary (``web_url``, ``zmq_url``, frames, ...)
        once the scene is on the server; prints it by default.
    stop
        Optional event that ends serving when set (else only Ctrl-C does).

    Raises
    ------
    PortInUseError
        If ``port`` is taken.
    """
    stop = stop or threading.Event()
    server = MeshcatServer(port=port).start()
    try:
        summary = {"web_url": server.web_url, "zmq_url": server.zmq_url, **send_scene(server, logs, options)}
        announce(summary)
        while not stop.is_set():
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return summary
