#!/usr/bin/env python3
"""Checks that a `view.html` draws the layout in a real browser.

    check_view.py VIEW.html [OUT.png] [--min-colours N] [--min-pixels N]

Opens the page in headless Chromium with software WebGL (SwiftShader), first to read
the state the page reports (`data-viewer` on <html>: "ready", "no-webgl" or "error"),
then to take a screenshot, and checks that the screenshot shows the patches: at least
N distinct hues (default 8), each on at least a minimum number of pixels, on a canvas
that is not blank. Exits 0 with a one-line summary, 1 with a clear message otherwise.

Standard library only (the PNG is decoded here with zlib and struct), so that CI needs
nothing but python3 and chromium. CHROMIUM names the browser binary;
CHECK_VIEW_CHROMIUM_FLAGS adds flags (e.g. --disable-3d-apis, to see the check fail).
"""

import argparse
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

WIDTH, HEIGHT = 1024, 768
# Software GL: the machines have no GPU, and headless Chromium refuses SwiftShader
# for WebGL unless told that it is wanted.
GL_FLAGS = [
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]
# Hue bins of 4°: the patch palette's hues are 20° apart or more, and shading changes
# brightness, not hue, so one patch colour stays in one or two neighbouring bins.
HUE_BINS = 90
# Below this chroma (max − min of R, G, B) a pixel counts as grey: the background,
# black arcs, white nodes, the panel, antialiased edges.
MIN_CHROMA = 24


def fail(message):
    print(f"check_view: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def find_chromium():
    explicit = os.environ.get("CHROMIUM")
    if explicit:
        return explicit
    for name in ["chromium", "chromium-browser", "google-chrome", "google-chrome-stable"]:
        path = shutil.which(name)
        if path:
            return path
    fail("no chromium found (install Debian's `chromium` package, or set CHROMIUM)")


def run_chromium(chromium, profile, extra, url):
    """Runs headless Chromium once; returns (stdout, stderr)."""
    cmd = [
        chromium,
        "--headless=new",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-extensions",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        f"--user-data-dir={profile}",
        f"--window-size={WIDTH},{HEIGHT}",
        # Lets the page's script and first frame run before the DOM dump or shot.
        "--virtual-time-budget=10000",
        *GL_FLAGS,
        # For trying the check itself, e.g. with --disable-3d-apis.
        *os.environ.get("CHECK_VIEW_CHROMIUM_FLAGS", "").split(),
        *extra,
        url,
    ]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    except subprocess.TimeoutExpired:
        fail("chromium did not finish within 180 s")
    except OSError as e:
        fail(f"cannot run {chromium}: {e}")
    return done.stdout, done.stderr, done.returncode


def page_state(dom):
    """The page's own report: (state, message) from data-viewer and #message."""
    m = re.search(r"<html[^>]*\bdata-viewer=\"([^\"]*)\"", dom)
    state = m.group(1) if m else None
    msg = re.search(r"<div id=\"message\"[^>]*>(.*?)</div>", dom, re.S)
    text = re.sub(r"<[^>]+>", "", msg.group(1)).strip() if msg else ""
    return state, text


# ---- PNG decoding: 8-bit RGB and RGBA, not interlaced, all five filter types ----


def decode_png(data):
    """Returns (width, height, rows) with rows a list of bytes objects in RGB."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG file")
    pos, header, idat = 8, None, []
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("PNG without IHDR")
    width, height, depth, colour, _compression, _filter, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace != 0:
        raise ValueError(
            f"unsupported PNG (bit depth {depth}, colour type {colour}, interlace {interlace})"
        )
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(b"".join(idat))
    stride = width * bpp
    if len(raw) < height * (stride + 1):
        raise ValueError("PNG image data too short")
    rows, prev = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        ftype = raw[start]
        line = bytearray(raw[start + 1 : start + 1 + stride])
        if ftype == 1:  # Sub
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 0xFF
        elif ftype == 2:  # Up
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 0xFF
        elif ftype == 3:  # Average
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 0xFF
        elif ftype == 4:  # Paeth
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 0xFF
        elif ftype != 0:
            raise ValueError(f"bad PNG filter type {ftype} in row {y}")
        prev = line
        if bpp == 4:
            # Alpha dropped: Chromium's screenshots are opaque.
            rgb = bytearray(3 * width)
            rgb[0::3], rgb[1::3], rgb[2::3] = line[0::4], line[1::4], line[2::4]
            rows.append(bytes(rgb))
        else:
            rows.append(bytes(line))
    return width, height, rows


def hue_bin(r, g, b, hi, chroma):
    if hi == r:
        h = ((g - b) / chroma) % 6.0
    elif hi == g:
        h = (b - r) / chroma + 2.0
    else:
        h = (r - g) / chroma + 4.0
    return int(h / 6.0 * HUE_BINS) % HUE_BINS


def analyse(width, height, rows):
    """(hue histogram, pixels differing from the most common colour, total pixels)."""
    hist = [0] * HUE_BINS
    counts = {}
    for row in rows:
        for i in range(0, 3 * width, 3):
            r, g, b = row[i], row[i + 1], row[i + 2]
            key = (r << 16) | (g << 8) | b
            counts[key] = counts.get(key, 0) + 1
            hi, lo = max(r, g, b), min(r, g, b)
            if hi - lo >= MIN_CHROMA:
                hist[hue_bin(r, g, b, hi, hi - lo)] += 1
    background = max(counts.values()) if counts else 0
    return hist, width * height - background, width * height


def hue_clusters(hist, min_pixels):
    """Runs of neighbouring hue bins that each hold at least `min_pixels` (circular):
    one run per distinct colour seen."""
    occupied = [n >= min_pixels for n in hist]
    if all(occupied):
        return 1 if sum(hist) else 0
    if not any(occupied):
        return 0
    start = occupied.index(False)
    clusters, inside = 0, False
    for k in range(HUE_BINS):
        o = occupied[(start + k) % HUE_BINS]
        if o and not inside:
            clusters += 1
        inside = o
    return clusters


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("html", help="the view.html to check")
    ap.add_argument("png", nargs="?", help="where to keep the screenshot (default: a temp file)")
    ap.add_argument("--min-colours", type=int, default=8, help="distinct hues required (8)")
    ap.add_argument("--min-pixels", type=int, default=300, help="pixels per hue bin (300)")
    args = ap.parse_args()

    if not os.path.isfile(args.html):
        fail(f"{args.html}: no such file")
    url = "file://" + os.path.abspath(args.html)
    chromium = find_chromium()
    with tempfile.TemporaryDirectory(prefix="check_view.") as tmp:
        shot = os.path.abspath(args.png) if args.png else os.path.join(tmp, "view.png")
        if os.path.exists(shot):
            os.remove(shot)

        dom, err, code = run_chromium(chromium, os.path.join(tmp, "p1"), ["--dump-dom"], url)
        state, message = page_state(dom)
        if state == "no-webgl":
            fail(f"WebGL is unavailable in headless Chromium ({chromium}); the page says: {message}")
        if state == "error":
            fail(f"the viewer's script failed: {message}")
        if state != "ready":
            tail = "\n".join(err.strip().splitlines()[-5:])
            fail(f"the page never reported ready (chromium exit {code}); last stderr lines:\n{tail}")

        _, err, code = run_chromium(chromium, os.path.join(tmp, "p2"), [f"--screenshot={shot}"], url)
        if not os.path.isfile(shot):
            tail = "\n".join(err.strip().splitlines()[-5:])
            fail(f"chromium wrote no screenshot (exit {code}); last stderr lines:\n{tail}")
        with open(shot, "rb") as f:
            data = f.read()
        try:
            width, height, rows = decode_png(data)
        except (ValueError, zlib.error, struct.error) as e:
            fail(f"{shot}: {e}")

    hist, drawn, total = analyse(width, height, rows)
    coloured = sum(hist)
    clusters = hue_clusters(hist, args.min_pixels)
    where = args.png or "(temporary)"
    if drawn < total // 50:
        fail(f"the screenshot is blank: {drawn} of {total} pixels differ from the background ({where})")
    if clusters < args.min_colours:
        fail(
            f"the screenshot shows {clusters} distinct patch colours, fewer than "
            f"{args.min_colours} ({coloured} coloured pixels of {total}; screenshot {where})"
        )
    print(
        f"check_view: ok: {os.path.basename(args.html)} draws {clusters} distinct patch colours "
        f"on {100 * coloured / total:.0f}% of a {width}x{height} screenshot ({where})"
    )


if __name__ == "__main__":
    main()
