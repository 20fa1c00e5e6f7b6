"""A real browser flies ``rotorloss live``: headless Chromium (the system's; no
download) loads the live page and clicks "Fail rotor 3" with the mouse,
through the Chrome DevTools protocol.  The protocol runs over Chromium's
``--remote-debugging-pipe`` (NUL-separated JSON on file descriptors 3 and
4), so the test needs nothing beyond the standard library.

Set ROTORLOSS_LIVE_SCREENSHOT=FILE.png to keep the screenshot taken after
the click (docs/figures/live_view.png is made that way).
"""

import base64
import json
import os
import re
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

ALTITUDE_LOSS_M = 0.5  # the issue's bound on the altitude lost after the click [m]
CLICK_SLACK_S = 0.3  # the click is read between 0.05 s increments, plus the page's latency [s]
SIZE = (1280, 800)  # viewport [px]
PANEL = 250  # the controls panel on the right [px], left out of the colour count
SETTLE_S = 4.0  # from the click to "Stop" [s]
RED_TIMEOUT_S = 60.0  # the lost rotor's red must show on the page within this of the click [s]
# (14-21 s measured with four processes on two cores; the suite runs two workers)


class DevTools:
    """Chromium under the DevTools protocol over a pipe (one page)."""

    def __init__(self, chromium, url, profile, size=SIZE):
        cmd_r, self._cmd = os.pipe()
        self._rep, rep_w = os.pipe()
        args = [chromium, "--headless", "--no-sandbox", "--disable-gpu",
                "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}", "--remote-debugging-pipe", url]
        # Chromium wants the pipe on descriptors 3 and 4 exactly.
        hop = ("import os, sys; os.dup2(int(sys.argv[1]), 3); os.dup2(int(sys.argv[2]), 4); "
               "os.execv(sys.argv[3], sys.argv[3:])")
        self.proc = subprocess.Popen([sys.executable, "-c", hop, str(cmd_r), str(rep_w)] + args,
                                     pass_fds=(cmd_r, rep_w), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(cmd_r)
        os.close(rep_w)
        self._buf, self._id, self.session = b"", 0, None
        pages = [t for t in self.send("Target.getTargets")["targetInfos"] if t["type"] == "page"]
        self.session = self.send("Target.attachToTarget",
                                 {"targetId": pages[0]["targetId"], "flatten": True})["sessionId"]
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False})

    def send(self, method, params=None, timeout=30.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if self.session:
            msg["sessionId"] = self.session
        os.write(self._cmd, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + timeout
        while True:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"Chromium did not answer {method} in {timeout:g} s")
            if select.select([self._rep], [], [], left)[0]:
                chunk = os.read(self._rep, 1 << 20)
                if not chunk:
                    raise RuntimeError("Chromium closed the DevTools pipe")
                self._buf += chunk

    def evaluate(self, expression):
        return self.send("Runtime.evaluate",
                         {"expression": expression, "returnByValue": True})["result"].get("value")

    def control_centre(self, label):
        """The centre (x, y) [px] of the Meshcat control labelled ``label``, or None."""
        return self.evaluate(
            "(() => { for (const e of document.querySelectorAll("
            "'li.cr span.property-name, div.close-button')) { if (e.textContent.trim() == "
            f"{json.dumps(label)}) {{ const r = e.getBoundingClientRect(); "
            "return r.width > 0 ? [r.x + r.width / 2, r.y + r.height / 2] : null; } } "
            "return null; })()")

    def click(self, xy):
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.send("Input.dispatchMouseEvent", {"type": kind, "x": xy[0], "y": xy[1],
                                                   "button": "left", "clickCount": 1})

    def screenshot(self, path):
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))
        return path

    def close(self):
        try:
            self.send("Browser.close", timeout=5.0)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._cmd)
        os.close(self._rep)


def red_fraction(png):
    """Fraction of the 3-D view's pixels in the lost rotor's red (hue within
    8 deg of 0, saturated, not dark); the controls panel is left out."""
    from matplotlib.colors import rgb_to_hsv
    from matplotlib.image import imread
    img = imread(str(png))[..., :3]
    hsv = rgb_to_hsv(np.clip(img[:, :img.shape[1] - PANEL], 0.0, 1.0))
    h = hsv[..., 0] * 360.0
    red = ((h <= 8.0) | (h >= 352.0)) & (hsv[..., 1] >= 0.7) & (hsv[..., 2] >= 0.25)
    return float(np.mean(red))


def _wait(what, cond, timeout):
    end = time.monotonic() + timeout
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > end:
            raise TimeoutError(f"{what} within {timeout:g} s")
        time.sleep(0.1)


def _url_from(stderr, timeout=60.0):
    end = time.monotonic() + timeout
    seen = []
    while time.monotonic() < end:
        if select.select([stderr], [], [], 0.5)[0]:
            line = stderr.readline()
            if not line:
                break
            seen.append(line)
            m = re.search(r"Meshcat: (http://\S+)", line)
            if m:
                return m.group(1)
    raise AssertionError(f"no Meshcat URL from rotorloss live: {''.join(seen)[-500:]}")


def test_a_browser_click_fails_rotor_3_and_the_vehicle_recovers(tmp_path, chromium):
    duration = 60.0  # an upper bound: the browser's "Stop" ends the session
    # The clock starts when the browser connects (--wait).
    live = subprocess.Popen([sys.executable, "-m", "rotorloss_drake", "live", "--port", "0",
                             "--duration", f"{duration:g}", "--wait", "60", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    browser = None
    try:
        url = _url_from(live.stderr)
        browser = DevTools(chromium, url, tmp_path / "profile")
        _wait("the live controls", lambda: browser.control_centre("Fail rotor 3"), 60.0)
        opener = browser.control_centre("Open Controls")
        if opener:  # headless Chromium shows Meshcat's panel closed
            browser.click(opener)
        button = _wait("an open controls panel", lambda: browser.control_centre("Fail rotor 3"),
                       10.0)
        time.sleep(1.5)  # let the vehicle hover first
        before = browser.screenshot(tmp_path / "before.png")
        browser.click(button)
        t_click = time.time()
        # The lost rotor turns red at the click: polled until it shows on the
        # page (at most RED_TIMEOUT_S; a loaded machine delays the page, and
        # the printed latency says by how much).  Each screenshot costs the
        # software renderer CPU that the live flight needs: one a second.
        time.sleep(1.5)
        latency = None
        while True:
            after = browser.screenshot(tmp_path / "after.png")
            if red_fraction(after) > 1e-4:
                latency = time.time() - t_click
                break
            if time.time() > t_click + RED_TIMEOUT_S:
                break
            time.sleep(1.0)
        print(f"click to the red rotor on the page: {latency} s")
        keep = os.environ.get("ROTORLOSS_LIVE_SCREENSHOT")
        if keep:
            shutil.copyfile(after, keep)
        # Settled: twice the ~2 s the vehicle takes to come back within 0.3 m.
        time.sleep(max(0.0, t_click + SETTLE_S - time.time()))
        browser.click(browser.control_centre("Stop"))
        out, err = live.communicate(timeout=30.0)
    finally:
        if browser is not None:
            browser.close()
        if live.poll() is None:
            live.kill()
            live.communicate()
    assert live.returncode == 0, err
    r = json.loads(out)
    fails = [e for e in r["events"] if e["kind"] == "fail"]
    assert len(fails) == 1, r["events"]
    e = fails[0]
    assert e["rotors"] == [3] and e["source"] == "button"
    # Rotor 3 is lost at the click: in wall time, and in simulated time.  At
    # real time the simulated clock is the wall time since started_wall_time;
    # on a loaded machine (the default run flies tests side by side) the
    # flight falls behind the wall clock, never ahead of it, so the lag is
    # bounded above only when the session kept real time.
    assert abs(e["wall_time"] - t_click) < CLICK_SLACK_S, e["wall_time"] - t_click
    lag = (t_click - r["started_wall_time"]) - e["time"]
    rtf = r["realtime_factor_achieved"]
    print(f"simulated clock behind the wall clock at the click: {lag:.2f} s "
          f"(achieved real-time factor {rtf:.2f})")
    assert lag > -CLICK_SLACK_S, (e["time"], t_click - r["started_wall_time"])
    if rtf >= 0.98:
        assert lag < CLICK_SLACK_S, (e["time"], t_click - r["started_wall_time"], rtf)
    det = [d for d in r["events"] if d["kind"] == "detected"]
    assert len(det) == 1 and det[0]["rotors"] == [3]
    assert det[0]["time"] == pytest.approx(e["time"] + 0.1, abs=0.01)
    assert [x["kind"] for x in r["events"]][-1] == "stop"
    assert r["session_time_s"] >= e["time"] + SETTLE_S - CLICK_SLACK_S  # time to settle
    assert r["outcome"] == "recovered" and not r["crashed"] and r["final_case"] == [3]
    assert r["failure_time"] == pytest.approx(e["time"], abs=1e-9)
    assert r["altitude_lost_m"] < ALTITUDE_LOSS_M, r["altitude_lost_m"]
    # The screenshots: no red before the click; the lost rotor's red disc after.
    assert red_fraction(before) < 2e-5, red_fraction(before)
    assert red_fraction(after) > 1e-4, (red_fraction(after), f"no red {RED_TIMEOUT_S} s "
                                        "after the click")
