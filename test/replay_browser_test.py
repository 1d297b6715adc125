#!/usr/bin/env python3
"""The replay page in headless Chromium (docs/replay.md).

usage: replay_browser_test.py APPS_DIR SOURCE_DIR

Makes the replay page of a short rollout, screenshots it at two steps, and checks that the 3D view
is not blank, that the two frames differ, that the page reports the episode and step counts of the
rollout's own --json records (body data attributes) and that it logs nothing to the console (a
healthy page logs nothing; errors and uncaught exceptions show as CONSOLE lines). Exits 77 (CTest
SKIP_RETURN_CODE) with the reason when no Chromium is installed.
"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

SKIP = 77
WINDOW = (1000, 800)
# The 3D view's box in the screenshot at WINDOW (CSS pixels): below the header, left of the panel.
VIEW_BOX = (0, 110, 740, 500)


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def read_png(path):
    """(width, height, rows of (r, g, b) tuples) of an 8-bit non-interlaced RGB or RGBA PNG."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", chunk)
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace:
        raise ValueError(f"{path}: unsupported PNG (depth {depth}, colour type {colour}, interlace {interlace})")
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prev = [], bytearray(stride)
    for y in range(height):
        base = y * (stride + 1)
        ftype, line = raw[base], bytearray(raw[base + 1:base + 1 + stride])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if ftype == 1:
                line[x] = (line[x] + a) & 255
            elif ftype == 2:
                line[x] = (line[x] + b) & 255
            elif ftype == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x:x + 3]) for x in range(0, stride, bpp)])
        prev = line
    return width, height, rows


def crop(png, box):
    width, height, rows = png
    sx, sy = width / WINDOW[0], height / WINDOW[1]  # device pixels per CSS pixel
    x0, y0, x1, y1 = int(box[0] * sx), int(box[1] * sy), int(box[2] * sx), int(box[3] * sy)
    return [row[x0:x1] for row in rows[y0:y1]]


def chromium(exe, profile, args, url, timeout=120):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
           "--disable-extensions", f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
           "--enable-logging=stderr", "--v=0"] + args + [url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def console_lines(stderr):
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    apps, _src = sys.argv[1], sys.argv[2]
    exe = find_chromium()
    if not exe:
        print("SKIP: no chromium on PATH (Debian: apt-get install -y --no-install-recommends chromium)")
        return SKIP
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)

    tmp = tempfile.mkdtemp(prefix="coopnav_replay_browser_")
    try:
        page = os.path.join(tmp, "replay.html")
        report = os.path.join(tmp, "report.json")
        # maze_mix: walls, cylinders and moving boxes; greedy with the intervention gets overridden.
        run = subprocess.run([os.path.join(apps, "coopnav-inspect"), "rollout", "maze_mix", "--policy", "greedy",
                              "--episodes", "2", "--seed", "1", "--json", report, "--replay", page],
                             capture_output=True, text=True, timeout=300)
        check(run.returncode == 0, f"rollout with --replay exits 0 ({run.stderr.strip()[:300]})")
        if run.returncode != 0:
            return 1
        with open(report) as f:
            records = json.load(f)["records"]
        steps = [r["steps"] for r in records]
        print(f"     {len(records)} episodes of {steps} steps, page {os.path.getsize(page)} bytes")
        url = "file://" + page

        # The page after load, at a step of the second episode.
        step = min(5, steps[1])
        dom = chromium(exe, os.path.join(tmp, "profile-dom"), ["--dump-dom"], f"{url}#episode=1&step={step}")
        m = re.search(r"<body([^>]*)>", dom.stdout)
        check(dom.returncode == 0 and m is not None, f"--dump-dom printed the page (exit {dom.returncode})")
        attrs = dict(re.findall(r'(data-[a-z-]+)="([^"]*)"', m.group(1))) if m else {}
        check(attrs.get("data-ready") == "true", f"the script finished (data-ready={attrs.get('data-ready')!r})")
        check("data-error" not in attrs, f"no error reported by the page ({attrs.get('data-error')!r})")
        check(attrs.get("data-episodes") == str(len(records)), f"data-episodes {attrs.get('data-episodes')!r} == {len(records)}")
        check(attrs.get("data-steps") == str(steps[1]), f"data-steps {attrs.get('data-steps')!r} == {steps[1]} (episode 1)")
        check(attrs.get("data-episode") == "1" and attrs.get("data-step") == str(step),
              f"the URL's episode and step were applied ({attrs.get('data-episode')!r}, {attrs.get('data-step')!r})")
        console = console_lines(dom.stderr)
        check(not console, "no console messages" + ("".join("\n       " + c for c in console[:5])))

        # Two frames of the first episode.
        frames = []
        for k in (2, max(3, (2 * steps[0]) // 3)):
            shot = os.path.join(tmp, f"step{k}.png")
            r = chromium(exe, os.path.join(tmp, f"profile-{k}"), [f"--screenshot={shot}"], f"{url}#episode=0&step={k}")
            check(r.returncode == 0 and os.path.exists(shot), f"screenshot at step {k}")
            console = console_lines(r.stderr)
            check(not console, f"no console messages at step {k}" + ("".join("\n       " + c for c in console[:5])))
            if os.path.exists(shot):
                frames.append((k, crop(read_png(shot), VIEW_BOX)))
        for k, view in frames:
            colours = len({p for row in view for p in row})
            check(colours > 300, f"the 3D view at step {k} is not blank ({colours} distinct colours)")
        if len(frames) == 2:
            (ka, a), (kb, b) = frames
            changed = sum(pa != pb for ra, rb in zip(a, b) for pa, pb in zip(ra, rb))
            check(changed > 500, f"steps {ka} and {kb} differ in the 3D view ({changed} pixels)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("replay_browser_test: " + ("FAILED: " + "; ".join(failures) if failures else "all checks passed"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
