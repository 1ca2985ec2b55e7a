"""RViz under Xvfb: start a virtual X server and rviz on it, take screenshots of the whole screen
(xwd | convert) and count the pixels of given colours by hue. Used by test_rviz_screenshot.py and
scripts/screenshot."""
import colorsys
import os
import shutil
import signal
import subprocess
import time

import numpy as np

SCREEN = (1280, 800)


class Xvfb:
    """A private X server; its display number is picked by Xvfb itself (-displayfd)."""

    def __init__(self, size=SCREEN):
        if shutil.which("Xvfb") is None:
            raise RuntimeError("Xvfb not found: install the Debian package xvfb (scripts/setup)")
        read_fd, write_fd = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "%dx%dx24" % size,
             "-nolisten", "tcp", "+extension", "GLX"],
            pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write_fd)
        with os.fdopen(read_fd) as f:
            number = f.readline().strip()
        if not number:
            self.proc.kill()
            raise RuntimeError("Xvfb did not report a display number")
        self.display = ":" + number

    def close(self):
        stop(self.proc)


def stop(proc, timeout=10.0):
    """SIGINT, then SIGTERM, then SIGKILL, to this one process (group)."""
    if proc is None or proc.poll() is not None:
        return
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig) if getattr(proc, "own_group", False) else proc.send_signal(sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=timeout)
            return
        except subprocess.TimeoutExpired:
            continue


def start_rviz(display, config, log_path):
    """rviz -d config on `display`; its output goes to log_path."""
    if shutil.which("rviz") is None:
        raise RuntimeError("rviz not found: install the Debian package rviz (scripts/setup)")
    env = dict(os.environ, DISPLAY=display)
    log = open(log_path, "w")
    proc = subprocess.Popen(["rviz", "-d", config], env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    proc.own_group = True
    return proc


def screenshot(display, png_path):
    """The whole screen of `display` as a PNG (xwd -root | convert xwd:- png)."""
    if os.path.exists(png_path):
        os.remove(png_path)  # an earlier screenshot must never be read as this one
    xwd = subprocess.run(["xwd", "-root", "-silent", "-display", display], check=True,
                         stdout=subprocess.PIPE, timeout=30).stdout
    subprocess.run(["convert", "xwd:-", "png:" + png_path], input=xwd, check=True, timeout=30)
    return png_path


def load_rgb(png_path):
    from PIL import Image
    with Image.open(png_path) as im:
        return np.asarray(im.convert("RGB"))


def hue_of(rgb):
    """Hue in degrees of an (r, g, b) colour in 0..255."""
    return 360.0 * colorsys.rgb_to_hsv(*(c / 255.0 for c in rgb))[0]


def colour_counts(rgb, targets, hue_tol=10.0, min_saturation=0.3, min_value=0.15):
    """For each name -> (r, g, b) in `targets`, the number of pixels of that hue (within hue_tol
    degrees), saturated and bright enough. Hue survives alpha blending over the grey background,
    so translucent faces count as well as opaque outlines."""
    from matplotlib.colors import rgb_to_hsv
    hsv = rgb_to_hsv(rgb.astype(np.float64) / 255.0)
    h, s, v = 360.0 * hsv[..., 0], hsv[..., 1], hsv[..., 2]
    ok = (s >= min_saturation) & (v >= min_value)
    counts = {}
    for name, colour in targets.items():
        d = np.abs(h - hue_of(colour))
        d = np.minimum(d, 360.0 - d)
        counts[name] = int(np.count_nonzero(ok & (d <= hue_tol)))
    return counts


def wait_for(predicate, timeout, period=0.5):
    """Polls predicate() until it is truthy or `timeout` seconds pass; returns its last value."""
    deadline = time.monotonic() + timeout
    value = predicate()
    while not value and time.monotonic() < deadline:
        time.sleep(period)
        value = predicate()
    return value
