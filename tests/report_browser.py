#!/usr/bin/env python3
"""The report page in a real browser: headless Chromium, driven over the DevTools protocol on a
pipe (--remote-debugging-pipe: JSON messages ending in NUL on file descriptors 3 and 4, so no
websocket library is needed).

  report_browser.py check PAGE [--screenshot PNG]   every image loaded (naturalWidth > 0), no
      console error, every table has rows, every internal link resolves, no script element, event
      handler or javascript: link; a full-page screenshot
  report_browser.py catches-faults PAGE             the checks fail on copies of the page with an
      image removed, a table emptied, a link broken, a script error, an event handler and an
      alert, and pass on the page
  report_browser.py self-test                        as catches-faults, on a small page of its own

Exit 0 when the checks pass, 1 when they fail, 77 (CTest's skip) when no Chromium is installed
(scripts/install-report-deps.sh installs it; with CTOL_REQUIRE_BROWSER set, 1 instead).
"""

import base64
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path
from urllib.parse import unquote, urlparse

SKIP = 77
BROWSERS = ["chromium-headless-shell", "chromium", "chromium-browser", "google-chrome"]
LIB_BROWSERS = ["/usr/lib/chromium/chromium-headless-shell", "/usr/lib/chromium/chromium"]


def find_browser():
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return next((p for p in LIB_BROWSERS if os.access(p, os.X_OK)), None)


def lift(fd):
    """`fd` moved to a descriptor of 10 or more."""
    high = fcntl.fcntl(fd, fcntl.F_DUPFD, 10)
    os.close(fd)
    return high


class Browser:
    """One headless browser process and its DevTools pipe."""

    def __init__(self, executable, profile):
        to_browser_r, self.to_browser = os.pipe()
        self.from_browser, from_browser_w = os.pipe()
        # The child's ends above fd 9, so that moving them onto 3 and 4 overwrites neither.
        to_browser_r, from_browser_w = (lift(fd) for fd in (to_browser_r, from_browser_w))

        def plumbing():  # in the child: the protocol's fds 3 (commands in) and 4 (replies out)
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self.process = subprocess.Popen(
            [executable, "--headless", "--remote-debugging-pipe", "--no-sandbox",
             "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
             "--disable-extensions", "--allow-file-access-from-files",
             f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=plumbing, pass_fds=(3, 4))  # kept open after plumbing()
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.buffer = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None, timeout=60):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.to_browser, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self.read(deadline)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.keep(reply)

    def keep(self, event):
        """Keeps an event for the checks; a dialog (alert, confirm) is dismissed at once, as it
        would stop the page until answered."""
        self.events.append(event)
        if event.get("method") == "Page.javascriptDialogOpening":
            message = {"id": -len(self.events), "method": "Page.handleJavaScriptDialog",
                       "params": {"accept": False}, "sessionId": event.get("sessionId")}
            os.write(self.to_browser, json.dumps(message).encode() + b"\0")

    def read(self, deadline):
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("the browser did not answer")
            chunk = os.read(self.from_browser, 1 << 20)
            if not chunk:
                raise RuntimeError("the browser closed its pipe")
            self.buffer += chunk
        text, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(text)

    def wait_for(self, method, timeout=60):
        deadline = time.monotonic() + timeout
        while True:
            for i, event in enumerate(self.events):
                if event.get("method") == method:
                    return self.events.pop(i)
            self.keep(self.read(deadline))

    def close(self):
        try:
            self.send("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


# Runs in the page once it has loaded; returns what the checks need.
INSPECT = """
(async () => {
  const images = [...document.images];
  await Promise.all(images.map(i => i.complete ? null :
      new Promise(done => { i.onload = done; i.onerror = done; })));
  const anchors = [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href'));
  return JSON.stringify({
    images: images.map(i => ({src: i.getAttribute('src'), width: i.naturalWidth})),
    tables: [...document.querySelectorAll('table')].map((t, n) => ({
      index: n, caption: (t.caption ? t.caption.textContent : ''),
      section: (t.closest('section') || {id: ''}).id,
      rows: t.tBodies.length ? [...t.tBodies].reduce((s, b) => s + b.rows.length, 0)
                             : t.rows.length - (t.tHead ? t.tHead.rows.length : 0)})),
    fragments: anchors.filter(h => h.startsWith('#')).map(h => ({
      href: h, found: !!document.getElementById(decodeURIComponent(h.slice(1)))})),
    files: anchors.filter(h => !h.startsWith('#') && !/^[a-z]+:/i.test(h)),
    scripts: document.scripts.length + [...document.querySelectorAll('*')].filter(e =>
        [...e.attributes].some(a => a.name.startsWith('on'))).length
        + anchors.filter(h => /^\s*javascript:/i.test(h)).length,
    height: Math.ceil(document.documentElement.scrollHeight)
  });
})()
"""


def inspect_page(browser, page, screenshot=None):
    """Opens `page` in a new tab of `browser` and returns (facts, console errors); writes the
    full-page screenshot when asked."""
    target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget",
                           {"targetId": target, "flatten": True})["sessionId"]
    try:
        for domain in ("Page.enable", "Runtime.enable", "Log.enable"):
            browser.send(domain, session=session)
        viewport = {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False}
        browser.send("Emulation.setDeviceMetricsOverride", viewport, session=session)
        browser.send("Page.navigate", {"url": Path(page).resolve().as_uri()}, session=session)
        browser.wait_for("Page.loadEventFired")
        result = browser.send("Runtime.evaluate", {"expression": INSPECT, "awaitPromise": True,
                                                   "returnByValue": True}, session=session)
        if "exceptionDetails" in result:
            raise RuntimeError(f"inspecting the page: {result['exceptionDetails']}")
        facts = json.loads(result["result"]["value"])
        if screenshot:
            viewport["height"] = min(facts["height"], 16000)
            browser.send("Emulation.setDeviceMetricsOverride", viewport, session=session)
            shot = browser.send("Page.captureScreenshot",
                                {"format": "png", "captureBeyondViewport": True},
                                session=session)
            Path(screenshot).write_bytes(base64.b64decode(shot["data"]))
        browser.send("Runtime.evaluate", {"expression": "0"}, session=session)  # late events in
        errors = console_errors(e for e in browser.events if e.get("sessionId") == session)
    finally:
        browser.events = [e for e in browser.events if e.get("sessionId") != session]
        browser.send("Target.closeTarget", {"targetId": target})
    return facts, errors


def console_errors(events):
    errors = []
    for event in events:
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            errors.append(details.get("exception", {}).get("description") or details.get("text"))
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                   for a in params.get("args", [])))
        elif method == "Page.javascriptDialogOpening":
            errors.append(f"{params.get('type', 'a')} dialog: {params.get('message')}")
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            entry = params["entry"]
            errors.append(f"{entry.get('text')} {entry.get('url', '')}".strip())
    return errors


def problems_of(page, facts, errors):
    """Every way the page falls short, one line each (empty when it passes)."""
    found = []
    for image in facts["images"]:
        if image["width"] <= 0:
            found.append(f"image {image['src']} did not load (naturalWidth 0)")
    for table in facts["tables"]:
        if table["rows"] <= 0:
            found.append(f"table {table['index']} of section '{table['section']}' "
                         f"{table['caption']!r} has no rows")
    for fragment in facts["fragments"]:
        if not fragment["found"]:
            found.append(f"link {fragment['href']} names no element of the page")
    folder = Path(page).resolve().parent
    for href in facts["files"]:
        path = unquote(urlparse(href).path)
        if not (folder / path).exists():
            found.append(f"link {href} names no file beside the page")
    if facts["scripts"]:
        found.append(f"{facts['scripts']} script elements, event handlers or javascript: links "
                     "(the report writes none: markup from a results file)")
    found += [f"console error: {e}" for e in errors]
    return found


def check(browser, page, screenshot=None, quiet=False):
    facts, errors = inspect_page(browser, page, screenshot)
    found = problems_of(page, facts, errors)
    if not quiet:
        print(f"report_browser: {page}: {len(facts['images'])} images, {len(facts['tables'])} "
              f"tables, {len(facts['fragments']) + len(facts['files'])} internal links")
        for line in found:
            print(f"report_browser: FAIL {line}")
        if screenshot:
            print(f"report_browser: wrote {screenshot}")
    return found


# ---- proving the checks can fail ----------------------------------------------------------------
def png_bytes(width=4, height=3):
    """A small grey PNG, written with the standard library."""
    def chunk(kind, data):
        return (len(data).to_bytes(4, "big") + kind + data
                + zlib.crc32(kind + data).to_bytes(4, "big"))
    rows = b"".join(b"\0" + b"\x80" * width for _ in range(height))
    header = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 0, 0, 0, 0])
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows))
            + chunk(b"IEND", b""))


def write_sample_page(folder):
    (folder / "figures").mkdir(parents=True)
    (folder / "figures" / "a.png").write_bytes(png_bytes())
    (folder / "index.html").write_text(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>t</title></head>"
        "<body><nav><a href=\"#one\">one</a></nav><section id=\"one\">"
        "<a href=\"figures/a.png\"><img src=\"figures/a.png\" alt=\"a\"></a>"
        "<table><thead><tr><th>x</th></tr></thead><tbody><tr><td>1</td></tr></tbody></table>"
        "</section></body></html>\n", encoding="utf-8")
    return folder / "index.html"


def remove_first_image(folder, text):
    """Deletes the file of the page's first image; None when the page has none."""
    start = text.find('<img src="')
    if start < 0:
        return None
    start += len('<img src="')
    (folder / unquote(text[start:text.index('"', start)])).unlink()
    return text


def empty_first_table(folder, text):
    """The page with the rows of its first table taken out; None when it has no table."""
    start = text.find("<tbody>")
    if start < 0:
        return None
    start += len("<tbody>")
    return text[:start] + text[text.index("</tbody>", start):]


# (what is done to a copy of the page, what the checks must then say)
FAULTS = [
    ("an image removed", remove_first_image, "did not load"),
    ("a table emptied", empty_first_table, "has no rows"),
    ("a link broken", lambda folder, text: text.replace(
        "</body>", '<a href="#nowhere">x</a></body>'), "names no element"),
    ("a script error", lambda folder, text: text.replace(
        "</body>", "<script>throw new Error('fault injected')</script></body>"),
     "console error"),
    ("an event handler", lambda folder, text: text.replace(
        "</body>", '<b onmouseover="void 0">x</b></body>'), "event handlers"),
    ("an alert", lambda folder, text: text.replace(
        "</body>", "<script>alert('fault injected')</script></body>"), "alert dialog"),
]


def catches_faults(browser, page):
    """The page passes; each fault, made on a copy, makes the checks fail as it should."""
    failures = []
    found = check(browser, page, quiet=True)
    if found:
        failures.append(f"the page itself fails: {found}")
    for name, fault, expected in FAULTS:
        with tempfile.TemporaryDirectory(prefix="ctol-report-fault-") as scratch:
            copy = Path(scratch) / "page"
            shutil.copytree(Path(page).resolve().parent, copy,
                            ignore=shutil.ignore_patterns("screenshot.png"))
            index = copy / Path(page).name
            text = fault(copy, index.read_text(encoding="utf-8"))
            if text is None:
                print(f"report_browser: {name}: the page has nothing to break this way")
                continue
            index.write_text(text, encoding="utf-8")
            found = [line for line in check(browser, index, quiet=True) if expected in line]
            print(f"report_browser: {name}: "
                  + (f"caught ({found[0]})" if found else "NOT caught"))
            if not found:
                failures.append(f"{name} was not caught")
    return failures


def main(argv):
    if len(argv) < 2 or argv[1] not in ("check", "catches-faults", "self-test"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    executable = find_browser()
    if executable is None:
        if os.environ.get("CTOL_REQUIRE_BROWSER"):  # CI: a missing browser is a failure
            print("report_browser: error: no Chromium installed", file=sys.stderr)
            return 1
        print("report_browser: skipped: no Chromium installed "
              "(scripts/install-report-deps.sh installs chromium-headless-shell)")
        return SKIP
    mode = argv[1]
    if mode != "self-test" and (len(argv) < 3 or not Path(argv[2]).is_file()):
        print(f"report_browser: error: no page {argv[2] if len(argv) > 2 else ''}",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="ctol-report-browser-") as scratch:
        browser = Browser(executable, Path(scratch) / "profile")
        try:
            if mode == "self-test":
                failures = catches_faults(browser, write_sample_page(Path(scratch) / "sample"))
            elif mode == "check":
                screenshot = argv[4] if len(argv) > 4 and argv[3] == "--screenshot" else None
                failures = check(browser, argv[2], screenshot)
            else:
                failures = catches_faults(browser, argv[2])
        finally:
            browser.close()
    if mode != "check":  # check() has printed its lines
        for line in failures:
            print(f"report_browser: FAIL {line}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
