#!/usr/bin/python3
"""Opens a campaign's report.html in headless Chromium (Debian's `chromium`) and checks it, or
times how long it takes to load.

    check_report_html.py DIR/report.html [--min-images N] [--min-videos N]
        Loads the page and fails (status 1, each problem on a line) on a console error, an
        uncaught exception, a resource that did not load, or an <img> or <video> that does not
        resolve: every image is loaded eagerly and decoded (naturalWidth > 0), every video's
        metadata loaded (videoWidth > 0) without an error. Fewer images or videos than asked
        for fail too, so that a page without its gallery does not pass.

    check_report_html.py DIR/report.html --loads N
        Loads the page N times and prints the time from navigation start to the end of the load
        event (the Navigation Timing entry), median, min and max, in milliseconds.

Chromium is driven through the DevTools protocol over --remote-debugging-pipe (file
descriptors 3 and 4, messages separated by NUL), with the standard library alone. It runs
headless, without a GPU and without the sandbox (CI runs it as root).
"""

import argparse
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

CHROMIUM = os.environ.get("TRAYTWIN_CHROMIUM", "/usr/bin/chromium")

# resolves every <img> and <video> of the page; the lazy ones are made to load now
CHECK_MEDIA_JS = r"""
(async () => {
  const bad = [];
  const images = [...document.images];
  await Promise.all(images.map(async (img) => {
    img.loading = 'eager';
    try { await img.decode(); } catch (e) {}
    if (!(img.complete && img.naturalWidth > 0)) bad.push('image ' + img.getAttribute('src'));
  }));
  // a link to a pick's video becomes its <video> when followed (report.html's script)
  document.querySelectorAll('a[data-video]').forEach((a) => a.click());
  const videos = [...document.querySelectorAll('video')];
  await Promise.all(videos.map((v) => new Promise((resolve) => {
    let settled = false;
    const done = (ok, why) => {
      if (settled) return;
      settled = true;
      if (!ok) bad.push('video ' + v.getAttribute('src') + ': ' + why);
      resolve();
    };
    v.addEventListener('loadedmetadata',
        () => done(v.videoWidth > 0, 'no picture'), {once: true});
    const codes = {1: 'aborted', 2: 'network error', 3: 'decoding error',
                   4: 'format not supported'};
    v.addEventListener('error', () => done(false, v.error
        ? ((codes[v.error.code] || 'error ' + v.error.code) + ' ' + v.error.message).trim()
        : 'error'),
        {once: true});
    setTimeout(() => done(false, 'no metadata in 20 s'), 20000);
    v.preload = 'metadata';
    v.load();
  })));
  return {images: images.length, videos: videos.length, bad: bad};
})()
"""


class Browser:
    """One headless Chromium with one page, spoken to through the DevTools pipe."""

    def __init__(self):
        self.profile = tempfile.mkdtemp(prefix="traytwin_chromium_")
        to_chrome_r, self.to_chrome = os.pipe()
        self.from_chrome, from_chrome_w = os.pipe()
        args = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
                "--remote-debugging-pipe", "--user-data-dir=" + self.profile,
                "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--mute-audio", "--disable-background-networking", "about:blank"]

        def fds():
            os.dup2(to_chrome_r, 3)
            os.dup2(from_chrome_w, 4)

        self.proc = subprocess.Popen(args, pass_fds=(3, 4), preexec_fn=fds,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.buffer = b""
        self.next_id = 0
        self.events = []
        self.session = None
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)
        attached = self.call("Target.attachToTarget",
                             {"targetId": target["targetId"], "flatten": True}, session=False)
        self.session = attached["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(domain + ".enable")

    def close(self):
        try:
            self.call("Browser.close", session=False)
            self.proc.wait(timeout=10)
        except Exception:  # a browser that does not close in time is killed
            self.proc.kill()
            self.proc.wait()
        os.close(self.to_chrome)
        os.close(self.from_chrome)
        shutil.rmtree(self.profile, ignore_errors=True)

    def _read(self, deadline):
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self.from_chrome, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe (exit %s)" % self.proc.poll())
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method, params=None, session=True, timeout=60):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self.to_chrome, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError("%s: %s" % (method, reply["error"]))
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def wait_for(self, method, timeout=60):
        deadline = time.monotonic() + timeout
        while True:
            for i, event in enumerate(self.events):
                if event["method"] == method:
                    return self.events.pop(i)
            self.events.append(self._read(deadline))

    def load(self, url):
        self.events = []
        self.call("Page.navigate", {"url": url})
        self.wait_for("Page.loadEventFired")

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", {"expression": expression, "awaitPromise": True,
                                                "returnByValue": True})
        if "exceptionDetails" in result:
            raise RuntimeError("page script failed: %s" % result["exceptionDetails"])
        return result["result"]["value"]

    def errors(self):
        """The console errors, uncaught exceptions and failed loads seen since the last load."""
        out = []
        for e in self.events:
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                d = p["exceptionDetails"]
                out.append("exception: %s" % d.get("exception", {}).get("description", d["text"]))
            elif e["method"] == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
                out.append("console.%s: %s" % (p["type"], " ".join(
                    str(a.get("value", a.get("description", ""))) for a in p["args"])))
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                entry = p["entry"]
                out.append("%s: %s %s" % (entry["source"], entry["text"], entry.get("url", "")))
        return out


def check(browser, url, min_images, min_videos):
    browser.load(url)
    media = browser.evaluate(CHECK_MEDIA_JS)
    problems = browser.errors() + media["bad"]
    if media["images"] < min_images:
        problems.append("%d images, fewer than %d" % (media["images"], min_images))
    if media["videos"] < min_videos:
        problems.append("%d videos, fewer than %d" % (media["videos"], min_videos))
    for p in problems:
        print("report.html: " + p)
    print("%s: %d images, %d videos, %d problems" % (url, media["images"], media["videos"],
                                                    len(problems)))
    return 1 if problems else 0


def bench(browser, url, loads):
    times = []
    for _ in range(loads):
        browser.load(url)
        # the load event's end is set once its handlers return: wait for it
        ms = browser.evaluate("""new Promise((resolve) => { const read = () => {
            const n = performance.getEntriesByType('navigation')[0];
            if (n && n.loadEventEnd > 0) resolve(n.loadEventEnd - n.startTime);
            else setTimeout(read, 5); }; read(); })""")
        times.append(ms)
    print("%s: load %d times, navigation start to load event end: median %.0f ms, min %.0f ms, "
          "max %.0f ms" % (url, loads, statistics.median(times), min(times), max(times)))
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("page", help="the report.html to open")
    parser.add_argument("--min-images", type=int, default=0)
    parser.add_argument("--min-videos", type=int, default=0)
    parser.add_argument("--loads", type=int, default=0, help="time N loads instead of checking")
    args = parser.parse_args()
    page = pathlib.Path(args.page).resolve()
    if not page.is_file():
        print("check_report_html.py: %s: no such file" % args.page, file=sys.stderr)
        return 2
    if not os.access(CHROMIUM, os.X_OK):
        print("check_report_html.py: %s not found (Debian's chromium package)" % CHROMIUM,
              file=sys.stderr)
        return 2
    browser = Browser()
    try:
        if args.loads > 0:
            return bench(browser, page.as_uri(), args.loads)
        return check(browser, page.as_uri(), args.min_images, args.min_videos)
    finally:
        browser.close()


if __name__ == "__main__":
    sys.exit(main())
