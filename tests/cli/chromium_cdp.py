"""A headless Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe), Python
standard library only: load a page, evaluate JavaScript, send mouse input, take screenshots, and
collect the page's uncaught exceptions, console errors and the URLs it requested."""
import base64
import json
import os
import select
import subprocess
import tempfile
import time

# The flags of this machine's notes for a root, offline, headless Chromium; WebGL is SwiftShader's
# (software), which Chromium only offers without the deprecated silent fallback when asked.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--hide-scrollbars", "--mute-audio"]


class ProtocolError(RuntimeError):
    pass


class Chromium:
    def __init__(self, binary, width=1200, height=800, timeout_s=60):
        self.timeout_s = timeout_s
        self.profile = tempfile.TemporaryDirectory(prefix="mrnav-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def child_fds():  # the protocol's pipe is fd 3 (commands in) and fd 4 (replies out)
            # Through fresh descriptors: a pipe end may already be 3 or 4, and dup2 onto itself would
            # leave it close-on-exec.
            r, w = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(r, 3)
            os.dup2(w, 4)

        self.proc = subprocess.Popen(
            [binary, *FLAGS, "--remote-debugging-pipe", "--user-data-dir=" + self.profile.name,
             "--window-size=%d,%d" % (width, height), "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=child_fds, close_fds=False)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events = []
        self.errors = []  # uncaught exceptions and console.error messages of the page
        self.requests = []  # URLs the page asked for since the last load()
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Network"):
            self.call(domain + ".enable", session=True)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=width, height=height,
                  deviceScaleFactor=1, mobile=False)

    def close(self):
        try:
            self.call("Browser.close")
        except (ProtocolError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)
        self.profile.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _read_message(self, deadline):
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_browser], [], [], left)[0]:
                raise ProtocolError("no answer from chromium within %d s" % self.timeout_s)
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise ProtocolError("chromium closed the protocol pipe (exit status %s)" % self.proc.poll())
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def _note_event(self, m):
        self.events.append(m)
        p = m.get("params", {})
        if m["method"] == "Runtime.exceptionThrown":
            d = p["exceptionDetails"]
            self.errors.append("uncaught: " + d.get("exception", {}).get("description", d.get("text", "?")))
        elif m["method"] == "Network.requestWillBeSent":
            self.requests.append(p["request"]["url"])
        elif m["method"] == "Runtime.consoleAPICalled" and p.get("type") == "error":
            words = (str(a.get("value", a.get("description", ""))) for a in p["args"])
            self.errors.append("console.error: " + " ".join(words))

    def call(self, method, session=False, **params):
        """Sends one command (to the page's session when `session`) and returns its result."""
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while True:
            m = self._read_message(deadline)
            if "method" in m:
                self._note_event(m)
            elif m.get("id") == self._next_id:
                if "error" in m:
                    raise ProtocolError("%s: %s" % (method, m["error"].get("message")))
                return m.get("result", {})

    def wait_event(self, method):
        deadline = time.monotonic() + self.timeout_s
        seen = len(self.events)
        while True:
            for m in self.events[seen:]:
                if m["method"] == method:
                    return m.get("params", {})
            seen = len(self.events)
            m = self._read_message(deadline)
            if "method" in m:
                self._note_event(m)

    def load(self, url):
        self.events.clear()
        self.requests.clear()
        self.call("Page.navigate", session=True, url=url)
        self.wait_event("Page.loadEventFired")
        self.frame()

    def js(self, expression):
        """The value of a JavaScript expression in the page (a promise is awaited)."""
        r = self.call("Runtime.evaluate", session=True, expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            what = r["exceptionDetails"].get("exception", {}).get("description")
            raise ProtocolError("in page: %s: %s" % (expression[:80], what))
        return r["result"].get("value")

    def frame(self):
        """Returns once the page has painted a frame."""
        self.js("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))")

    def wait_for(self, expression, timeout_s=10):
        """Polls a JavaScript condition until it is true; returns whether it became true."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.js(expression):
                return True
            time.sleep(0.05)
        return False

    def mouse(self, kind, x, y, button="left"):
        buttons = {"none": 0, "left": 1, "right": 2, "middle": 4}[button]
        self.call("Input.dispatchMouseEvent", session=True, type=kind, x=x, y=y, button=button,
                  buttons=0 if kind == "mouseReleased" else buttons, clickCount=0 if kind == "mouseMoved" else 1)

    def drag(self, x0, y0, x1, y1, button="left", steps=8):
        self.mouse("mouseMoved", x0, y0, "none")
        self.mouse("mousePressed", x0, y0, button)
        for k in range(1, steps + 1):
            self.mouse("mouseMoved", x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps, button)
        self.mouse("mouseReleased", x1, y1, button)
        self.frame()

    def click(self, x, y):
        self.mouse("mouseMoved", x, y, "none")
        self.mouse("mousePressed", x, y)
        self.mouse("mouseReleased", x, y)
        self.frame()

    def wheel(self, x, y, delta_y):
        self.call("Input.dispatchMouseEvent", session=True, type="mouseWheel", x=x, y=y, deltaX=0, deltaY=delta_y)
        self.frame()

    def screenshot(self, path, clip=None):
        """Writes a PNG of the page (or of clip = (x, y, width, height) in CSS pixels)."""
        params = {"format": "png"}
        if clip:
            params["clip"] = {"x": clip[0], "y": clip[1], "width": clip[2], "height": clip[3], "scale": 1}
        data = self.call("Page.captureScreenshot", session=True, **params)["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))
