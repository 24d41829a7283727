"""Hostile inputs against the ``drakegrasp`` command, as a new user would try them, counted.

Usage: ``python tools/hostile_inputs.py [--drakegrasp PATH] [--json]``. Each case runs the
command as its own process on a workspace of files made once (a finished suite's folder, another
suite's folder, the user's own files, outline drawings, pipes, links). A case passes when the
command exits with status 2 and one line on stderr, with no traceback, within ``CASE_SECONDS``,
and every file of the workspace is as it was (its bytes, or a link's target). Prints one line per
failure and the totals per class; exit status 1 if any case failed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: Longest a refusal may take, start of the process included (s).
CASE_SECONDS = 10.0
#: A suite that runs in a few seconds (no simulation): the finished folders are made with it.
QUICK_SUITE = "name: quick\nseed: 3\nverification: none\nmedia: 0\ncases:\n  - example: square-1\n"
SVG = '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">{}</svg>'


def state(root: Path) -> dict:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = Path(dirpath) / name
            rel = str(path.relative_to(root))
            if path.is_symlink():
                out[rel] = "link:" + os.readlink(path)
            elif path.is_file():
                out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                out[rel] = "folder" if path.is_dir() else "special"
    return out


class Server(threading.Thread):
    """A TCP port that answers, but not as Dask: silently, or as a web server."""

    def __init__(self, greeting: bytes):
        super().__init__(daemon=True)
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port, self.greeting, self.conns = self.sock.getsockname()[1], greeting, []

    def run(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.greeting:
                conn.sendall(self.greeting)


def workspace(root: Path, command: str) -> dict:
    """Files of every case under ``root``; returns names the cases use."""
    import ezdxf
    import numpy as np
    import cv2

    s = root / "suites"
    s.mkdir()
    (s / "quick.yaml").write_text(QUICK_SUITE)
    (s / "other.yaml").write_text(QUICK_SUITE.replace("name: quick", "name: other"))
    for name, suite in (("finished", "quick.yaml"), ("foreign", "other.yaml")):
        subprocess.run([command, "suite", str(s / suite), "--out", str(root / name), "--workers", "1",
                        "--no-progress"], check=True, capture_output=True)
    (root / "finished" / "notes.txt").write_text("the user's notes")
    (root / "user").mkdir()
    (root / "user" / "report.html").write_text("the user's page")
    (root / "user" / "results.jsonl").write_text('{"mine": 1}\n')
    (root / "linked").mkdir()
    (root / "victim").mkdir()
    (root / "victim" / "a.txt").write_text("outside --out")
    os.symlink(root / "victim", root / "linked" / "media")
    (root / "linked-rows").mkdir()
    os.symlink(root / "victim" / "a.txt", root / "linked-rows" / "results.jsonl")
    (root / "a-file").write_text("in the way")
    (root / "own").mkdir()
    for name in ("results.jsonl", "report.json", "report.html", "timings.jsonl"):
        (root / "own" / name).write_text(QUICK_SUITE)
    cv2.imwrite(str(s / "dark.png"), np.zeros((40, 40), np.uint8))
    cv2.imwrite(str(root / "outside.png"), np.zeros((40, 40), np.uint8))
    os.symlink(root / "outside.png", s / "link.png")
    os.mkfifo(s / "pipe.png")
    os.mkfifo(s / "pipe.svg")
    os.mkfifo(s / "pipe.dxf")
    (s / "folder.svg").mkdir()
    o = root / "outlines"
    o.mkdir()
    svg = {"rotate": '<rect width="10" height="10" transform="rotate(1e400)"/>',
           "skewX": '<rect width="10" height="10" transform="skewX(1e999)"/>',
           "skewY": '<rect width="10" height="10" transform="skewY(-1e999)"/>',
           "scale": '<rect width="10" height="10" transform="scale(1e400)"/>',
           "translate": '<rect width="10" height="10" transform="translate(1e400 0)"/>',
           "matrix-inf": '<rect width="10" height="10" transform="matrix(1 0 0 1 1e999 0)"/>',
           "matrix-huge": '<rect width="10" height="10" transform="matrix(1e300 0 0 1e300 0 0)"/>',
           "scale-tiny": '<rect width="10" height="10" transform="scale(1e-300)"/>',
           "circle-speck": '<circle cx="5" cy="5" r="1e-320"/>',
           "circle-inf": '<circle cx="5" cy="5" r="1e400"/>',
           "circle-negative": '<circle cx="5" cy="5" r="-5"/>',
           "rect-negative": '<rect width="-10" height="10"/>',
           "rect-inf": '<rect width="1e999" height="10"/>',
           "path-inf": '<path d="M 0 0 L 1e400 0 L 5 5 Z"/>',
           "path-huge": '<path d="M 0 0 L 1e300 0 L 5 5 Z"/>',
           "arc-speck": '<path d="M 0 0 A 1e-320 1e-320 0 0 1 1e-320 0 Z"/>',
           "arc-huge": '<path d="M 0 0 A 1e300 1e300 0 0 1 10 0 Z"/>',
           "cubic-huge": '<path d="M 0 0 C 1e300 1e300 -1e300 1e300 10 0 Z"/>',
           "quad-huge": '<path d="M 0 0 Q 1e300 -1e300 10 0 Z"/>',
           "smooth-huge": '<path d="M 0 0 S 1e300 1e300 10 0 Z"/>',
           "cubic-big": '<path d="M 0 0 C 1e30 1e30 -1e30 1e30 10 0 Z"/>',
           "polygon-inf": '<polygon points="0,0 1e999,0 10,10"/>',
           "many-digits": '<polygon points="0,0 ' + "9" * 5000 + ',0 10,10"/>'}
    for name, body in svg.items():
        (o / f"{name}.svg").write_text(SVG.format(body))
    (o / "width-negative.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="-100mm" height="100mm" '
                                          'viewBox="0 0 100 100"><rect width="10" height="10"/></svg>')
    (o / "both-negative.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="-100mm" height="-100mm" '
                                         'viewBox="0 0 100 100"><rect width="10" height="10"/></svg>')
    (o / "viewbox-inf.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" '
                                       'viewBox="0 0 1e400 100"><rect width="10" height="10"/></svg>')
    (o / "width-inf.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="1e400mm" height="100mm" '
                                     'viewBox="0 0 100 100"><rect width="10" height="10"/></svg>')
    (o / "laughs.svg").write_text('<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa">'
                                  + "".join(f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">'
                                            for i in range(9))
                                  + ']><svg xmlns="http://www.w3.org/2000/svg"><title>&j;</title></svg>')
    (o / "empty.svg").write_text("")
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    (s / "bomb.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 60_000, 60_000, 8, 0, 0, 0, 0))
                                 + chunk(b"IDAT", zlib.compress(b"\0" * 1000)) + chunk(b"IEND", b""))
    (o / "binary.dxf").write_bytes(bytes(range(256)) * 40)

    def dxf(name, fill):
        doc = ezdxf.new()
        fill(doc)
        doc.saveas(o / f"{name}.dxf")

    dxf("circle-speck", lambda d: d.modelspace().add_circle((0, 0), 1e-320))
    dxf("arc-speck", lambda d: d.modelspace().add_arc((0, 0), 1e-320, 0, 90))
    dxf("circle-huge", lambda d: d.modelspace().add_circle((0, 0), 1e300))
    dxf("line-huge", lambda d: d.modelspace().add_line((0, 0), (1e300, 1e300)))

    def fan_out(levels, width):
        def fill(doc):
            block = None
            for level in range(levels):
                layout = doc.blocks.new(f"B{level}")
                for i in range(width):
                    if block is None:
                        layout.add_line((0, 0), (1, i + 1))
                    else:
                        layout.add_blockref(block, (i, 0))
                block = f"B{level}"
            doc.modelspace().add_blockref(block, (0, 0))
        return fill

    dxf("fan-out-10x10", fan_out(10, 10))
    dxf("fan-out-4x100", fan_out(4, 100))
    dxf("fan-out-2x1000", fan_out(3, 400))

    def self_insert(doc):
        doc.blocks.new("SELF").add_blockref("SELF", (0, 0))
        doc.modelspace().add_blockref("SELF", (0, 0))

    dxf("self-insert", self_insert)

    def minsert(doc):
        doc.blocks.new("L").add_line((0, 0), (1, 1))
        grid = doc.modelspace().add_blockref("L", (0, 0))
        grid.dxf.column_count = grid.dxf.row_count = 100_000
        grid.dxf.column_spacing = grid.dxf.row_spacing = 2.0

    dxf("minsert-1e10", minsert)
    return {"s": s, "o": o}


def cases(root: Path, names: dict, servers: dict) -> list[tuple[str, str, list[str]]]:
    """(class, name, argv) of every case."""
    s, o = names["s"], names["o"]
    quick = str(s / "quick.yaml")
    finished, foreign = str(root / "finished"), str(root / "foreign")
    out = []

    def suite_text(cls, name, text, extra=()):
        path = s / f"case-{len(out):03d}.yaml"
        path.write_text(text)
        out.append((cls, name, ["suite", str(path), "--out", str(root / f"out-{len(out):03d}"), *extra]))

    for address in ("tcp://127.0.0.1:1", "tcp://127.0.0.1:9", "tcp://localhost:2", "not a url", "http://127.0.0.1:80",
                    "tcp://127.0.0.1", "tcp://127.0.0.1:0", "tcp://127.0.0.1:70000", "tcp://:8786", "ws//x:1",
                    "tcp://no-such-host.invalid:8786", "", f"tcp://127.0.0.1:{servers['silent']}",
                    f"tcp://127.0.0.1:{servers['web']}", "tcp://127.0.0.1:8786/extra"):
        out.append(("scheduler", f"--scheduler {address!r}", ["suite", quick, "--out", finished, "--scheduler",
                                                                address]))
    for folder, extra in ((foreign, []), (foreign, ["--resume"]), (foreign, ["--only", "000-0000"]),
                          (str(root / "user"), []), (str(root / "user"), ["--resume"]),
                          (str(root / "linked"), []), (str(root / "linked"), ["--overwrite"]),
                          (str(root / "linked-rows"), []), (str(root / "linked-rows"), ["--resume"]),
                          (str(root / "linked-rows"), ["--overwrite"]),
                          ("", []), (" ", []), ("/proc", []), ("/proc/self/x", []), ("/sys/drakegrasp", []),
                          (str(root / "a-file"), []), (str(root / "a-file" / "sub"), []), ("/dev/null", []),
                          (finished, ["--resume", "--overwrite"])):
        out.append(("output folder", f"--out {folder!r} {' '.join(extra)}", ["suite", quick, "--out", folder, *extra]))
    for name in ("results.jsonl", "report.json", "report.html", "timings.jsonl"):
        for extra in ([], ["--overwrite"]):
            out.append(("output folder", f"suite file {name} in --out {extra}",
                        ["suite", str(root / "own" / name), "--out", str(root / "own"), *extra]))
    good = "cases: [{example: square-1}]"
    for text, name in ((f"seed: {'7' * 5000}\n{good}", "seed of 5000 digits"), (f"seed: {'7' * 4000}\n{good}", "seed of 4000 digits"),
                       (f"seed: {2 ** 63}\n{good}", "seed 2**63"), (f"seed: -1\n{good}", "seed -1"),
                       (f"seed: 1.5\n{good}", "seed 1.5"), (f"seed: .nan\n{good}", "seed nan"),
                       ("cases: [{part: part1, poses: 1000000000}]", "poses 1e9"),
                       ("cases: [{part: part1, poses: 100001}]", "poses 100001"),
                       ("cases: [{part: part1, poses: 0}]", "poses 0"), ("cases: [{part: part1, poses: -3}]", "poses -3"),
                       ("cases: [{shapes: {generator: random-notched, count: 1000000000}}]", "count 1e9"),
                       ("cases: [{shapes: {generator: random-notched, count: 60000}}, {shapes: {generator: "
                        "random-notched, count: 60000}}]", "two counts past the limit"),
                       (f"defaults: {{spacing: 1.0e-6}}\n{good}", "spacing 1e-6"),
                       ("defaults: {spacing: 1.0e-6}\ncases: [{shapes: {generator: random-notched, count: 2}}]",
                        "spacing 1e-6 on shapes"),
                       ("defaults: {spacing: 1.0e-5}\ncases: [{part: part3}]", "spacing 1e-5 on a part"),
                       ("defaults: {spacing: 1.0e-12}\ncases: [{example: disc}]", "spacing 1e-12"),
                       ("defaults: {spacing: 0}\ncases: [{example: disc}]", "spacing 0"),
                       ("defaults: {spacing: -1.0e-3}\ncases: [{example: disc}]", "spacing -1e-3"),
                       ("defaults: {spacing: .inf}\ncases: [{example: disc}]", "spacing inf"),
                       ("defaults: {delta_g: 1.0e+300}\ncases: [{example: disc}]", "delta_g 1e300"),
                       ("cases: [{example: disc, settings: {fingers: 1000000000000}}]", "fingers 1e12"),
                       ("cases: [{example: disc, settings: {fingers: 2}}]", "fingers 2"),
                       ("cases: [{example: disc, settings: {weights: [0.9, 0.9]}}]", "weights"),
                       ("cases: [{part: part1, camera_noise: {blur_sigma: 1.0e+300}}]", "blur 1e300"),
                       ("cases: [{part: part1, camera_noise: {pixel_sigma: .nan}}]", "pixel sigma nan"),
                       ("cases: [{part: part1, camera_noise: {exposure: -1}}]", "exposure -1"),
                       (f"media: 1000000\n{good}", "media 1e6"), (f"media: -1\n{good}", "media -1"),
                       (f"{good}\n{good}", "a key twice"), ("cases: [{example: disc, example: square-1}]", "a case key twice"),
                       ("a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,"
                        "*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\n"
                        + good, "alias bomb"),
                       ("[" * 5000 + "]" * 5000, "nested 5000 deep"), ("", "empty"), ("- a list", "a list"),
                       ("cases: {{{", "not YAML"), ("!!python/object/apply:os.system ['true']", "python tag"),
                       ("cases: [{image: /etc/hostname, pixel_size: 1.0e-4}]", "absolute path outside"),
                       ("cases: [{image: ../outside.png, pixel_size: 1.0e-4}]", "relative path outside"),
                       ("cases: [{image: link.png, pixel_size: 1.0e-4}]", "link out of the folder"),
                       ("cases: [{image: pipe.png, pixel_size: 1.0e-4}]", "image a pipe"),
                       ("cases: [{image: bomb.png, pixel_size: 1e-4}]", "image declaring 3.6e9 pixels"),
                       ("cases: [{outline: pipe.svg}]", "outline a pipe"),
                       ("cases: [{outline: folder.svg}]", "outline a folder"),
                       ("cases: [{image: missing.png, pixel_size: 1.0e-4}]", "image missing"),
                       ("cases: [{image: dark.png}]", "image without pixel size"),
                       ("cases: [{image: dark.png, pixel_size: 25.0}]", "pixel size 25 m"),
                       ("cases: [{outline: ../outlines/rotate.svg}]", "outline outside"),
                       ("cases: [{outline: 5}]", "outline a number"),
                       ("verification: full\ncases: [{shapes: {generator: random-notched}}]", "full on shapes"),
                       ("cases: [{shapes: {generator: blobs}}]", "unknown generator"),
                       ("cases: [{example: nope}]", "unknown example"), ("cases: [{part: [1, 2]}]", "part a list"),
                       (f"name: ''\n{good}", "empty name"), (f"junk: 1\n{good}", "unknown key"),
                       ("cases: [{example: disc, settings: {sparkle: 1}}]", "unknown setting")):
        suite_text("suite values", name, text)
    (s / "binary.yaml").write_bytes(bytes(range(128, 256)))
    (s / "huge.yaml").write_text("# " + "x" * (2 ** 21) + "\n" + good)
    for name, path in (("binary suite file", s / "binary.yaml"), ("2 MB suite file", s / "huge.yaml"),
                       ("suite file a pipe", s / "pipe.svg"), ("suite file a folder", s),
                       ("suite file missing", s / "missing.yaml")):
        out.append(("suite values", name, ["suite", str(path), "--out", str(root / "out-x")]))
    for name, flags in (("--workers 10000", ["--workers", "10000"]), ("--workers 0", ["--workers", "0"]),
                        ("--workers -1", ["--workers", "-1"]), ("--workers 5000 digits", ["--workers", "9" * 5000]),
                        ("--workers 1e3", ["--workers", "1e3"]), ("--only unknown", ["--only", "999-9999"]),
                        ("--only 5000 characters", ["--only", "x" * 5000]), ("--data-root missing", ["--data-root",
                                                                                                     "/nowhere"]),
                        ("--data-root ''", ["--data-root", ""])):
        out.append(("bounded work", name, ["suite", quick, "--out", str(root / "out-y"), *flags]))
    for path in sorted(o.iterdir()):
        out.append(("outline numbers", path.name, ["plan", str(path)]))
    for path in ("pipe.png", "pipe.svg", "pipe.dxf", "folder.svg", "bomb.png"):
        out.append(("outline numbers", f"plan {path}", ["plan", str(s / path), "--pixel-size", "1e-4"]
                    if path.endswith(".png") else ["plan", str(s / path)]))
    ex = ["plan", "--example", "square-1"]
    for flag, value in (("--spacing", "-1e-3"), ("--spacing", "-1E-3"), ("--finger-radius", "-.5e-3"),
                        ("--delta-g", "-1e+300"), ("--spacing", "-inf"), ("--spacing", "-nan"),
                        ("--max-candidates", "9" * 5000), ("--fingers", "9" * 5000), ("--max-edge-points", "-5"),
                        ("--scale", "1e400")):
        out.append(("values", f"{flag} {value[:12]}", [*ex, flag, value]))
    out.append(("values", "execute --pose 0.01 -5e-3 0.4 of an unknown scene",
                ["execute", "--scene", "nope", "--pose", "0.01", "-5e-3", "0.4"]))
    out.append(("values", "plan --scene --pose -1e300", ["plan", "--scene", "part1", "--pose", "0", "-1e300", "0"]))
    out.append(("values", "show --seed of 5000 digits", ["show", "--scene", "part1", "--seed", "9" * 5000]))
    for flag, value in (("--sample", "1000000000"), ("--sample", "1001"), ("--density", "1e300"),
                        ("--density", "-2.7e3"), ("--density", "1e-300")):
        out.append(("verify bounds", f"verify {flag} {value}", ["verify", "--example", "square-1", flag, value]))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drakegrasp", default=str(REPO / ".venv" / "bin" / "drakegrasp"), help="the command")
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    args = parser.parse_args(argv)
    servers = {"silent": Server(b""), "web": Server(b"HTTP/1.0 200 OK\r\n\r\nhello\n")}
    for server in servers.values():
        server.start()
    with tempfile.TemporaryDirectory(prefix="drakegrasp-hostile-") as folder:
        root = Path(folder)
        names = workspace(root, args.drakegrasp)
        todo = cases(root, names, {k: v.port for k, v in servers.items()})
        results, t0 = [], time.perf_counter()
        for cls, name, case_argv in todo:
            before = state(root)
            t = time.perf_counter()
            try:
                done = subprocess.run([args.drakegrasp, *case_argv], capture_output=True, text=True,
                                      timeout=3 * CASE_SECONDS, stdin=subprocess.DEVNULL, errors="replace")
                code, err, out = done.returncode, done.stderr, done.stdout
            except subprocess.TimeoutExpired:
                code, err, out = None, "", ""
            seconds = time.perf_counter() - t
            lines = err.strip().splitlines()
            after = state(root)
            changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
            why = [w for w, bad in (("exit status %s" % code, code != 2), (f"{len(lines)} lines on stderr", len(lines) != 1),
                                    ("a traceback", "Traceback" in err), ("output on stdout", bool(out)),
                                    (f"{seconds:.1f} s", seconds > CASE_SECONDS),
                                    (f"changed {changed[:3]}", bool(changed))) if bad]
            results.append({"class": cls, "case": name, "ok": not why, "why": why, "seconds": seconds,
                            "line": lines[0][:200] if lines else ""})
    for server in servers.values():
        server.sock.close()
    classes = {}
    for r in results:
        c = classes.setdefault(r["class"], [0, 0])
        c[0] += r["ok"]
        c[1] += 1
    passed = sum(r["ok"] for r in results)
    if args.json:
        print(json.dumps({"passed": passed, "cases": len(results), "classes": classes, "results": results}))
    else:
        for r in results:
            if not r["ok"]:
                print(f"FAILED {r['class']}: {r['case']}: {', '.join(r['why'])}: {r['line']}")
        for cls, (ok, n) in classes.items():
            print(f"{cls}: {ok} of {n}")
        slowest = max(results, key=lambda r: r["seconds"])
        print(f"{passed} of {len(results)} hostile inputs refused in one line, within {CASE_SECONDS:g} s, with every "
              f"file as it was (slowest {slowest['seconds']:.1f} s: {slowest['case']}); "
              f"{time.perf_counter() - t0:.0f} s in all")
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
