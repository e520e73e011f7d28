#!/usr/bin/env python3
"""`exot trax` driven by a TraX client written from the protocol (votchallenge/trax
docs/protocol.rst, version 3): the boxes of a session over data/demo_clip equal `exot track`'s
results.tsv on the same frames and weights, for file, memory (raw rgb) and data (PNG) images,
over stdin/stdout and over TCP (TRAX_SOCKET); re-initialisation; and malformed messages, each of
which must end the session with a quit carrying trax.reason, a message on stderr and exit code 1.

Usage: test_trax.py EXOT_BIN WEIGHTS CLIP_DIR SCRATCH_DIR
"""
import base64
import os
import shutil
import socket
import struct
import subprocess
import sys
import zlib

EXOT, WEIGHTS, CLIP, SCRATCH = sys.argv[1:5]
PREFIX = "@@TRAX:"
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)


# --- the message format, from the specification -------------------------------------------

def escape(s):
    return s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def message(name, args=(), props=()):
    parts = [PREFIX + name]
    parts += ['"%s"' % escape(a) for a in args]
    parts += ['"%s=%s"' % (k, escape(v)) for k, v in props]
    return " ".join(parts) + "\n"


def valid_key(k):
    return 0 < len(k) <= 64 and all(c.isalnum() or c in "._" for c in k)


def parse(line):
    """-> (name, [args], {props}); None for a line that is not a TraX message."""
    if not line.startswith(PREFIX):
        return None
    rest = line[len(PREFIX):].rstrip("\r\n")
    name, _, rest = rest.partition(" ")
    args, props, i = [], {}, 0
    while i < len(rest):
        if rest[i] == " ":
            i += 1
            continue
        quoted = rest[i] == '"'
        i += quoted
        tok, eq = "", -1
        while i < len(rest):
            c = rest[i]
            i += 1
            if c == "\\":
                e = rest[i]
                i += 1
                tok += "\n" if e == "n" else e
            elif quoted and c == '"':
                break
            elif not quoted and c == " ":
                break
            else:
                if c == "=" and eq < 0:
                    eq = len(tok)
                tok += c
        if eq > 0 and valid_key(tok[:eq]):
            props[tok[:eq]] = tok[eq + 1:]
        else:
            args.append(tok)
    return name, args, props


# --- images --------------------------------------------------------------------------------

def png_rgb(path):
    """(width, height, raw RGB rows) of an 8-bit RGB non-interlaced PNG (zlib + the 5 filters)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and color == 2 and interlace == 0, "test frames are 8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, bpp = zlib.decompress(idat), w * 3, 3
    out, prev = bytearray(), bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += line
        prev = line
    return w, h, bytes(out)


def file_image(path):
    return "file://" + path


def memory_image(path):
    w, h, rgb = png_rgb(path)
    return "image:%d;%d;rgb;%s" % (w, h, base64.b64encode(rgb).decode())


def data_image(path):
    return "data:image/png;" + base64.b64encode(open(path, "rb").read()).decode()


# --- the session ---------------------------------------------------------------------------

class Session:
    """A server process; `send` writes one message, `receive` returns the next TraX message."""

    def __init__(self, extra_env=None, tcp=None):
        env = dict(os.environ)
        env.update(extra_env or {})
        self.proc = subprocess.Popen([EXOT, "trax", "--weights", WEIGHTS, "--threads", "1", "--connect-timeout", "20"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        if tcp is not None:
            tcp.settimeout(60)
            conn, _ = tcp.accept()
            self.rfile = conn.makefile("rb")
            self.wfile = conn.makefile("wb")
            self.conn = conn
        else:
            self.rfile, self.wfile, self.conn = self.proc.stdout, self.proc.stdin, None

    def send(self, text):
        try:
            self.wfile.write(text.encode())
            self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server already ended the session; finish() checks how

    def receive(self):
        while True:
            line = self.rfile.readline()
            if not line:
                return None
            m = parse(line.decode())
            if m is not None:
                return m

    def close_input(self):
        try:
            self.wfile.close()
        except BrokenPipeError:
            pass
        if self.conn is not None:
            self.conn.shutdown(socket.SHUT_WR)

    def finish(self):
        self.close_input()
        if self.conn is not None:
            self.rfile.close()
            self.conn.close()
        err = self.proc.stderr.read().decode()
        rc = self.proc.wait(timeout=120)
        return rc, err


def read_results_tsv(path):
    rows = []
    with open(path) as f:
        header = f.readline().split("\t")
        for line in f:
            v = dict(zip(header, line.rstrip("\n").split("\t")))
            rows.append([float(v[k]) for k in ("x", "y", "w", "h")] + [int(v["exit"])])
    return rows


def check_hello(m):
    check(m is not None and m[0] == "hello", "the server starts with hello")
    if m is None:
        return
    p = m[2]
    check(p.get("trax.version") == "3", "trax.version=3 (got %r)" % p.get("trax.version"))
    check(p.get("trax.name") == "exot", "trax.name")
    check(p.get("trax.identifier", "").startswith("exot-"), "trax.identifier")
    check(p.get("trax.region") == "rectangle", "trax.region=rectangle")
    check(set(p.get("trax.image", "").split(";")) >= {"path", "memory", "buffer"}, "trax.image offers path, memory, buffer")
    check(p.get("trax.channels") == "color", "trax.channels=color")


def run_sequence(session, frames, init, ref, encoders, label, start=0):
    """initialize on frames[start], then track the rest; every box must equal ref's row."""
    for k in range(start, len(frames)):
        image = encoders[k % len(encoders)](frames[k])
        if k == start:
            session.send(message("initialize", [image, "%s,%s,%s,%s" % tuple(init)]))
        else:
            session.send(message("frame", [image]))
        m = session.receive()
        if m is None or m[0] != "state":
            check(False, "%s: frame %d answered by %r" % (label, k, m))
            return
        box = [float(v) for v in m[1][0].split(",")]
        want = ref[k - start]
        check(box == want[:4], "%s: frame %d box %s == results.tsv %s" % (label, k, box, want[:4]))
        conf = float(m[2]["confidence"])
        check(0 <= conf <= 1, "%s: frame %d confidence %g in [0,1]" % (label, k, conf))
        check(m[2]["exot.exit"] == str(want[4]), "%s: frame %d exit flag equals results.tsv" % (label, k))
        check((conf == 0) == (want[4] == 1) or k == start, "%s: frame %d confidence 0 exactly when exited" % (label, k))


def main():
    shutil.rmtree(SCRATCH, ignore_errors=True)
    os.makedirs(SCRATCH)
    # Frames under a folder whose name needs escaping (a space and a double quote).
    folder = os.path.join(SCRATCH, 'clip "a" b')
    os.makedirs(folder)
    names = sorted(n for n in os.listdir(CLIP) if n.endswith(".png"))[:12]
    for n in names:
        shutil.copy(os.path.join(CLIP, n), folder)
    shutil.copy(os.path.join(CLIP, "init.txt"), folder)
    frames = [os.path.join(folder, n) for n in names]
    init = open(os.path.join(CLIP, "init.txt")).read().strip().split(",")
    ref_tsv = os.path.join(SCRATCH, "results.tsv")
    subprocess.run([EXOT, "track", "--weights", WEIGHTS, "--frames", folder, "--out", ref_tsv, "--threads", "1", "--quiet"],
                   check=True, stdout=subprocess.DEVNULL)
    ref = read_results_tsv(ref_tsv)
    check(len(ref) == len(frames), "results.tsv has a row per frame")

    # stdin/stdout: a non-TraX line is let pass; file, memory and data images in turn; then a
    # second initialize on a later frame starts a new sequence (compared with its own track run).
    s = Session()
    check_hello(s.receive())
    s.send("a line without the prefix is not a message\n")
    run_sequence(s, frames, init, ref, [file_image, memory_image, data_image], "stdio")
    sub = os.path.join(SCRATCH, "from6")
    os.makedirs(sub)
    for f in frames[6:]:
        shutil.copy(f, sub)
    ref6_tsv = os.path.join(SCRATCH, "results6.tsv")
    init6 = ["%.17g" % v for v in ref[6][:4]]
    subprocess.run([EXOT, "track", "--weights", WEIGHTS, "--frames", sub, "--init", ",".join(init6), "--out", ref6_tsv,
                    "--threads", "1", "--quiet"], check=True, stdout=subprocess.DEVNULL)
    run_sequence(s, frames, init6, read_results_tsv(ref6_tsv), [file_image], "re-initialised", start=6)
    s.send(message("quit"))
    rc, err = s.finish()
    check(rc == 0, "quit ends the session with exit code 0 (got %d: %s)" % (rc, err))

    # TCP: the client listens, the server connects to TRAX_SOCKET (PORT, then HOST:PORT).
    for form in ("port", "host:port", "localhost:port"):
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.bind(("127.0.0.1", 0))
        srv.listen(1)
        port = srv.getsockname()[1]
        addr = {"port": str(port), "host:port": "127.0.0.1:%d" % port, "localhost:port": "localhost:%d" % port}[form]
        s = Session({"TRAX_SOCKET": addr}, tcp=srv)
        check_hello(s.receive())
        run_sequence(s, frames[:5], init, ref, [file_image], "tcp " + form)
        s.send(message("quit"))
        rc, err = s.finish()
        srv.close()
        check(rc == 0, "tcp %s: exit code 0 (got %d: %s)" % (form, rc, err))

    # Malformed sessions: (what is sent, a phrase the reason must hold).
    first = file_image(frames[0])
    init_msg = message("initialize", [first, ",".join(init)])
    tiny_rgb = "image:4;3;rgb;" + base64.b64encode(bytes(36)).decode()
    bad = [
        ("@@TRAX:bogus\n", "unknown message"),
        (message("frame", [first]), "frame before initialize"),
        (message("initialize", [first]), "expected 2"),
        (message("initialize", [first, "1,2,3"]), "rectangle"),
        (message("initialize", [first, "1,2,3,4,5,6"]), "rectangle"),
        (message("initialize", [first, "1,2,x,4"]), "not a finite number"),
        (message("initialize", [first, "10,10,0,5"]), "initialize"),
        ('@@TRAX:initialize "%s "1,2,3,4"\n' % escape(first), "text right after"),
        ('@@TRAX:initialize "%s" "1,2,3,4\n' % escape(first), "unterminated"),
        (message("initialize", ["file://" + os.path.join(SCRATCH, "missing.png"), "1,2,3,4"]), "missing.png"),
        (message("initialize", ["data:image/png;@@@@", "1,2,3,4"]), "base64"),
        (message("initialize", ["image:4;3;rgb;AAAA", "1,2,3,4"]), "bytes"),
        (message("initialize", ["http://example.com/a.png", "1,2,3,4"]), "URL"),
        (message("hello"), "server's message"),
        (init_msg + message("frame", [tiny_rgb]), "4x3"),
        (init_msg + message("frame", [first, first]), "expected 1"),
        (message("quit", ["now"]), "expected 0"),
        (init_msg, "without sending quit"),
    ]
    for text, phrase in bad:
        s = Session()
        s.receive()  # hello
        s.send(text)
        s.close_input()  # the end of the stream is the last malformation ("without sending quit")
        last = None
        while True:
            m = s.receive()
            if m is None:
                break
            last = m
        rc, err = s.finish()
        label = "malformed %r" % text[:70]
        check(rc == 1, "%s: exit code 1 (got %d)" % (label, rc))
        check("exot trax:" in err and phrase in err, "%s: stderr names the problem (%r in %r)" % (label, phrase, err))
        check(last is not None and last[0] == "quit" and phrase in last[2].get("trax.reason", ""),
              "%s: the server's last message is quit with trax.reason (got %r)" % (label, last))

    # No client listening at TRAX_SOCKET: an error after the timeout, not a hang.
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    p = subprocess.run([EXOT, "trax", "--weights", WEIGHTS, "--connect-timeout", "1"], env=dict(os.environ, TRAX_SOCKET=str(port)),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
    check(p.returncode == 1 and b"no TraX client listening" in p.stderr, "TRAX_SOCKET without a listener: %r" % p.stderr)
    p = subprocess.run([EXOT, "trax", "--weights", WEIGHTS], env=dict(os.environ, TRAX_SOCKET="localhost:x"),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
    check(p.returncode == 1 and b"is not PORT or HOST:PORT" in p.stderr, "malformed TRAX_SOCKET: %r" % p.stderr)
    p = subprocess.run([EXOT, "trax", "--weights", WEIGHTS], env=dict(os.environ, TRAX_SOCKET="example.com:4000"),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
    check(p.returncode == 1 and b"not a numeric" in p.stderr, "TRAX_SOCKET with a host name: %r" % p.stderr)

    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("trax: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
