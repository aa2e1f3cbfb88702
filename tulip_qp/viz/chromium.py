"""A headless Chromium driven over the DevTools protocol: load a page, run JavaScript, take screenshots.

The browser is started with ``--remote-debugging-pipe``: it reads protocol
messages (JSON, each ended by a NUL byte) on its file descriptor 3 and
writes replies and events on descriptor 4, so no port is opened and no
WebSocket client is needed. One :class:`HeadlessChromium` keeps one page
(tab); its viewport is set by :meth:`HeadlessChromium.set_window`, which
resizes the page the way a window resize does.

Used by the filmstrip (:mod:`tulip_qp.viz.filmstrip`) and the browser tests.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

#: Executable names tried in turn (Debian's package is ``chromium``).
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

#: Flags of a quiet, throw-away headless browser (software WebGL).
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--mute-audio",
    "--remote-debugging-pipe",
)


class ChromiumError(RuntimeError):
    """Chromium is missing, did not start, or a protocol command failed; the message says which."""


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on ``PATH``, else None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path is not None:
            return path
    return None


class HeadlessChromium:
    """One headless Chromium with one page, closed by :meth:`close` (or as a context manager).

    Parameters
    ----------
    width, height
        Initial viewport size (CSS pixels, device scale 1).
    executable
        Browser to run; default :func:`find_chromium`.
    timeout
        Seconds to wait for any reply of the browser.
    """

    def __init__(self, width: int = 1400, height: int = 800, executable: str | None = None, timeout: float = 60.0):
        executable = executable or find_chromium()
        if executable is None:
            raise ChromiumError("Chromium is not installed (Debian: apt-get install chromium)")
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="tulip-chromium-")
        self._next_id = 0
        self._buffer = b""
        self._events: list[dict] = []
        browser_reads, self._to_browser = _pipe_above(4)
        self._from_browser, browser_writes = _pipe_above(4)

        def descriptors_3_and_4() -> None:  # in the child, before exec: the protocol's fixed descriptors
            os.dup2(browser_reads, 3)
            os.dup2(browser_writes, 4)

        try:
            self._process = subprocess.Popen(
                [executable, *FLAGS, f"--user-data-dir={self._profile.name}", "about:blank"],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                close_fds=False,  # keeps the descriptors 3 and 4 made above (all others are non-inheritable)
                preexec_fn=descriptors_3_and_4,
            )
        except OSError as error:
            self._profile.cleanup()
            raise ChromiumError(f"could not start {executable}: {error}") from error
        finally:
            os.close(browser_reads)
            os.close(browser_writes)
        try:
            target = self.send("Target.createTarget", url="about:blank")["targetId"]
            self._session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
            self.send("Page.enable", session=True)
            self.send("Runtime.enable", session=True)
            self.set_window(width, height)
        except ChromiumError:
            self.close()
            raise

    def send(self, method: str, session: bool = False, **params) -> dict:
        """Send one protocol command and return its result (``session``: to the page, else to the browser)."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        try:
            os.write(self._to_browser, json.dumps(message).encode("utf-8") + b"\0")
        except OSError as error:
            raise ChromiumError(f"Chromium stopped answering ({error})") from error
        while True:
            reply = self._read()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise ChromiumError(f"{method}: {reply['error'].get('message', reply['error'])}")
                return reply.get("result", {})
            if "method" in reply:
                self._events.append(reply)

    def _read(self) -> dict:
        deadline = time.monotonic() + self.timeout
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0 or self._process.poll() is not None:
                raise ChromiumError(f"Chromium did not answer within {self.timeout:.0f} s (it may have crashed)")
            if not select.select([self._from_browser], [], [], min(remaining, 1.0))[0]:
                continue
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise ChromiumError("Chromium closed its protocol pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def set_window(self, width: int, height: int) -> None:
        """Resize the page's viewport to ``width`` x ``height`` CSS pixels (the page sees a resize)."""
        self.send(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=int(width),
            height=int(height),
            deviceScaleFactor=1,
            mobile=False,
        )

    def open(self, url: str, ready: str = "true", timeout: float = 60.0) -> None:
        """Load ``url`` and wait until the JavaScript expression ``ready`` is true in it.

        Raises :class:`ChromiumError` at once if the page's script throws, or after ``timeout`` s.
        """
        self._events.clear()
        self.send("Page.navigate", session=True, url=url)
        deadline = time.monotonic() + timeout
        while not self.evaluate(f"document.readyState === 'complete' && Boolean({ready})"):
            for event in self._events:
                if event.get("method") == "Runtime.exceptionThrown":
                    details = event["params"]["exceptionDetails"]
                    text = details.get("exception", {}).get("description") or details.get("text", "exception")
                    raise ChromiumError(f"{url}: the page's script failed: {text.splitlines()[0]}")
            if time.monotonic() > deadline:
                raise ChromiumError(f"{url} did not become ready ({ready}) within {timeout:.0f} s")
            time.sleep(0.05)

    def open_file(self, path: str | Path, ready: str = "true", fragment: str = "") -> None:
        """Load a local HTML file (optionally with ``#fragment``) and wait for ``ready``."""
        self.open(Path(path).resolve().as_uri() + (f"#{fragment}" if fragment else ""), ready)

    def evaluate(self, expression: str):
        """Value of a JavaScript expression in the page (awaited if it is a promise; JSON-serialisable)."""
        result = self.send(
            "Runtime.evaluate", session=True, expression=expression, returnByValue=True, awaitPromise=True
        )
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text", "exception")
            raise ChromiumError(f"JavaScript error: {text.splitlines()[0]}")
        return result["result"].get("value")

    def screenshot(self) -> bytes:
        """PNG of the viewport as it is drawn now (after the next frame)."""
        self.evaluate("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
        return base64.b64decode(self.send("Page.captureScreenshot", session=True, format="png")["data"])

    def close(self) -> None:
        """End the browser and remove its profile."""
        if self._process.poll() is None:
            try:
                os.write(self._to_browser, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
                self._process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self._process.kill()
                self._process.wait()
        for descriptor in (self._to_browser, self._from_browser):
            try:
                os.close(descriptor)
            except OSError:
                pass
        self._profile.cleanup()

    def __enter__(self) -> HeadlessChromium:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _pipe_above(lowest: int) -> tuple[int, int]:
    """A pipe (read end, write end) whose descriptors are both above ``lowest`` (so dup2 to 3 and 4 cannot clash)."""
    read, write = os.pipe()
    moved = tuple(fcntl.fcntl(end, fcntl.F_DUPFD_CLOEXEC, lowest + 1) for end in (read, write))
    os.close(read)
    os.close(write)
    return moved
