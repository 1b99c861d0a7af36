#!/usr/bin/python3
"""Robustness sweep of natlab: feed every command bad and edge inputs, one per case,
and classify each outcome as clear / vague / bad.

    scripts/robustness-sweep.py [--natlab build/natlab] [--out out/robustness-sweep.md]
                                [--only PATTERN] [--jobs 2] [--timeout 60] [--keep] [--list]

It builds a small valid workspace first (a dataset from tests/data/bvh, a one-epoch model with
tiny channels, a 6-stimulus set rendered at 64x36, a simulated session, ratings TSVs), derives
the cases from it, runs each in its own folder with a timeout, and prints (and writes as
Markdown) the table tried / clear / vague / bad, overall and per command, and every vague and
bad case with its command and message. Python 3 standard library only. See docs/robustness.md.

Classification of a case:
  bad    killed by a signal (rc < 0 or rc >= 128), "unexpected error" in the output, a timeout
         (hang), exit 0 where an error was expected, a valid edge input that failed, an input
         modified or deleted, NaN/inf in a written output (JSON, CSV/TSV, .npy/.npz, model
         tensors; stdout for commands whose stdout is the result), or a failed `check`.
  vague  non-zero exit whose message names none of: the offending file/path, option, key or
         value (and, for text inputs with `line=True`, no line number >= 1 beside it).
  clear  non-zero exit with a message naming it; or, for expect="ok"/"any", a success that
         passed every check (counted as clear, shown in the "ok" column).
"""

import argparse
import array
import ast
import concurrent.futures
import fnmatch
import hashlib
import io
import json
import math
import os
import pickle
import re
import shutil
import signal
import stat
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FIXTURES = REPO / "tests" / "data"
BANDAI = FIXTURES / "bvh" / "bandai-namco"
RUN_BVH = BANDAI / "dataset-1" / "dataset-1_run_normal_001.bvh"
RUN_JSON = BANDAI / "dataset-1" / "dataset-1_run_normal_001.json"
CC_DIR = FIXTURES / "bvh" / "cmu-cc-rig"
STRONG = FIXTURES / "analysis" / "strong.tsv"
WEAK = FIXTURES / "analysis" / "weak.tsv"

ENV = dict(os.environ, SDL_VIDEODRIVER="offscreen", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
           LC_ALL="C.UTF-8")
NATLAB = str(REPO / "build" / "natlab")

# --------------------------------------------------------------------------------------------
# file helpers (no numpy here)


def sha(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def wbytes(path, data):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())


def npy_parse(b):
    if b[:6] != b"\x93NUMPY":
        raise ValueError("not an npy")
    if b[6] == 1:
        hl = struct.unpack("<H", b[8:10])[0]
        off = 10
    else:
        hl = struct.unpack("<I", b[8:12])[0]
        off = 12
    header = ast.literal_eval(b[off:off + hl].decode("latin1"))
    return header, b[off + hl:]


def npy_make(descr, shape, data, fortran=False):
    h = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, tuple(shape))
    total = 10 + len(h) + 1
    h += " " * ((64 - total % 64) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h.encode("latin1") + data


def f32(vals):
    return array.array("f", vals).tobytes()


def npy_edit_floats(b, fn):
    """fn(list of floats, shape) -> (list, shape)"""
    header, data = npy_parse(b)
    a = array.array("f")
    a.frombytes(data[: len(data) // 4 * 4])
    vals, shape = fn(list(a), header["shape"])
    return npy_make(header["descr"], shape, f32(vals), header["fortran_order"])


def npz_edit(src, dst, edits=None, add=None):
    """edits: member -> bytes | None (drop) | callable(bytes) -> bytes"""
    edits = edits or {}
    zi = zipfile.ZipFile(src)
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        for info in zi.infolist():
            data = zi.read(info)
            if info.filename in edits:
                e = edits[info.filename]
                if e is None:
                    continue
                data = e(data) if callable(e) else e
            zo.writestr(info.filename, data)
        for name, data in (add or {}).items():
            zo.writestr(name, data)


def pt_edit(src, dst, edits):
    """Rewrite a TorchScript zip; edits keyed by the part after the archive's top folder."""
    zi = zipfile.ZipFile(src)
    with zipfile.ZipFile(dst, "w") as zo:
        for info in zi.infolist():
            data = zi.read(info)
            key = info.filename.split("/", 1)[1]
            if key in edits:
                e = edits[key]
                if e is None:
                    continue
                data = e(data) if callable(e) else e
            zo.writestr(info, data)


def pt_meta(fn):
    """data.pkl edit: replace the model's meta JSON string by fn(meta) (an object or raw str)."""
    def edit(d):
        i = d.find(b'{"config"')
        assert d[i - 5:i - 4] == b"X"
        n = struct.unpack("<I", d[i - 4:i])[0]
        new = fn(json.loads(d[i:i + n]))
        new = new.encode() if isinstance(new, str) else json.dumps(new, separators=(",", ":")).encode()
        return d[:i - 4] + struct.pack("<I", len(new)) + new + d[i + n:]
    return edit


def set_in(obj, path, value):
    o = obj
    for k in path[:-1]:
        o = o[k]
    if value is KeyError:
        del o[path[-1]]
    else:
        o[path[-1]] = value
    return obj


# --------------------------------------------------------------------------------------------
# non-finite scanning of outputs

NONFINITE_TOKEN = re.compile(r"(?<![A-Za-z0-9_])[-+]?(nan|inf|infinity)(?![A-Za-z0-9_])", re.I)


def floats_nonfinite(data, code):
    a = array.array(code)
    a.frombytes(data[: len(data) // a.itemsize * a.itemsize])
    for x in a:
        if not math.isfinite(x):
            return True
    return False


def npy_nonfinite(b):
    header, data = npy_parse(b)
    d = header["descr"]
    if d in ("<f4", "=f4", "|f4"):
        return floats_nonfinite(data, "f")
    if d in ("<f8", "=f8"):
        return floats_nonfinite(data, "d")
    return False


class _Dummy:
    def __init__(self, *a, **k):
        pass

    def __setstate__(self, s):
        self.state = s

    def __call__(self, *a, **k):
        return _Dummy()


class _PtUnpickler(pickle.Unpickler):
    def __init__(self, f):
        super().__init__(f)
        self.storages = {}

    def find_class(self, module, name):
        if module == "torch" and name.endswith("Storage"):
            return name
        if module == "collections" and name == "OrderedDict":
            import collections
            return collections.OrderedDict
        return type(name, (_Dummy,), {})

    def persistent_load(self, pid):
        if isinstance(pid, tuple) and len(pid) >= 3 and pid[0] == "storage":
            self.storages[str(pid[2])] = pid[1]
        return _Dummy()


def pt_nonfinite(path):
    """Names of float tensors with a NaN/inf in a TorchScript zip (empty: all finite)."""
    bad = []
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        pkl = [n for n in names if n.endswith("/data.pkl")]
        if not pkl:
            return bad
        top = pkl[0][: -len("data.pkl")]
        up = _PtUnpickler(io.BytesIO(z.read(pkl[0])))
        try:
            up.load()
        except Exception:
            pass
        for key, typ in up.storages.items():
            code = {"FloatStorage": "f", "DoubleStorage": "d"}.get(typ)
            if code and (top + "data/" + key) in names:
                if floats_nonfinite(z.read(top + "data/" + key), code):
                    bad.append("data/" + key)
        d = z.read(pkl[0])
        i = d.find(b'{"config"')
        if i > 0:
            n = struct.unpack("<I", d[i - 4:i])[0]
            if json_nonfinite(d[i:i + n].decode("utf-8", "replace")):
                bad.append("meta")
    return bad


def pt_largest_float(path):
    """'data/N' of the largest float tensor storage of a TorchScript zip (the one the model cases break)."""
    with zipfile.ZipFile(path) as z:
        pkl = [n for n in z.namelist() if n.endswith("/data.pkl")][0]
        top = pkl[: -len("data.pkl")]
        up = _PtUnpickler(io.BytesIO(z.read(pkl)))
        try:
            up.load()
        except Exception:
            pass
        keys = [k for k, t in up.storages.items() if t == "FloatStorage"]
        return "data/" + max(keys, key=lambda k: z.getinfo(top + "data/" + k).file_size)


def pt_edit_largest(src, dst, edit):
    pt_edit(src, dst, {pt_largest_float(src): edit})


def json_nonfinite(text):
    found = []

    def const(tok):
        found.append(tok)
        return 0.0
    try:
        json.loads(text, parse_constant=const)
    except ValueError:
        return False
    return bool(found)


def file_nonfinite(path):
    """A reason string when a written file holds a non-finite number, else None."""
    p = str(path)
    try:
        if os.path.getsize(p) > 64 << 20:
            return None
        if p.endswith(".json"):
            return "NaN/inf in JSON" if json_nonfinite(Path(p).read_text("utf-8", "replace")) else None
        if p.endswith((".csv", ".tsv")):
            for ln, line in enumerate(Path(p).read_text("utf-8", "replace").splitlines(), 1):
                for field in re.split(r"[\t,]", line):
                    if re.fullmatch(r"\s*[-+]?(nan|inf|infinity)\s*", field, re.I):
                        return "NaN/inf at line %d" % ln
            return None
        if p.endswith(".md"):
            m = NONFINITE_TOKEN.search(Path(p).read_text("utf-8", "replace"))
            return "'%s' in report" % m.group(0) if m else None
        if p.endswith(".npy"):
            return "NaN/inf in .npy" if npy_nonfinite(Path(p).read_bytes()) else None
        if p.endswith(".npz"):
            with zipfile.ZipFile(p) as z:
                for n in z.namelist():
                    if n.endswith(".npy") and npy_nonfinite(z.read(n)):
                        return "NaN/inf in member %s" % n
                    if n.endswith(".json") and json_nonfinite(z.read(n).decode("utf-8", "replace")):
                        return "NaN/inf in member %s" % n
            return None
        if p.endswith(".pt"):
            bad = pt_nonfinite(p)
            return "NaN/inf in model %s" % ", ".join(bad[:3]) if bad else None
    except (OSError, ValueError, zipfile.BadZipFile, SyntaxError, struct.error, IndexError):
        return None
    return None


# --------------------------------------------------------------------------------------------
# snapshots of a case folder and of inputs


def snapshot(root):
    """relative path -> (kind, hash) of everything under root (links not followed)."""
    out = {}
    root = Path(root)
    if not root.exists():
        return out
    for dp, dns, fns in os.walk(root):
        for n in dns + fns:
            p = Path(dp) / n
            rel = str(p.relative_to(root))
            st = os.lstat(p)
            if stat.S_ISREG(st.st_mode):
                out[rel] = ("f", sha(p) if st.st_size < (256 << 20) else st.st_size)
            elif stat.S_ISDIR(st.st_mode):
                out[rel] = ("d", None)
            elif stat.S_ISLNK(st.st_mode):
                out[rel] = ("l", os.readlink(p))
            elif stat.S_ISFIFO(st.st_mode):
                out[rel] = ("p", None)
            elif stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
                out[rel] = ("c", st.st_rdev)
            else:
                out[rel] = ("?", None)
    return out


def path_state(p):
    p = Path(p)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return None
    if stat.S_ISREG(st.st_mode):
        return ("f", sha(p))
    if stat.S_ISDIR(st.st_mode):
        return ("d", tuple(sorted((k, v) for k, v in snapshot(p).items() if v[0] != "d")))
    if stat.S_ISLNK(st.st_mode):
        return ("l", os.readlink(p))
    if stat.S_ISFIFO(st.st_mode):
        return ("p", None)
    if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
        return ("c", st.st_rdev)
    return ("?", None)


# --------------------------------------------------------------------------------------------
# cases

CASES = []

# words a message may use for an option instead of its flag (either names it)
SYNONYMS = {
    "--lr": ("learning rate",), "--warmup": ("warm-up", "warmup"), "--clip-grad": ("gradient clipping",),
    "--channels": ("channel widths", "channel width"), "--final-channels": ("final channel",),
    "--scale": ("pixels per metre", "scale"), "--conf-level": ("confidence level",),
    "--participant": ("participant ID", "participant"), "--k": ("neighbours", "k"), "--n": ("number of motions",),
    "--steps": ("steps", "blends"), "--a": ("clip index", "clip"), "--b": ("clip index", "clip"),
    "--test-fraction": ("test fraction",), "--crf": ("CRF",), "--jobs": ("jobs",), "--poses": ("poses",),
    "--times": ("times", "time"), "--stride": ("stride",), "--window": ("window",), "--hop": ("hop",),
    "--threads": ("threads",), "--seed": ("seed",), "--latent": ("latent",), "--epochs": ("epochs",),
    "--batch": ("batch",), "--noise": ("noise",), "--weight-decay": ("weight decay",), "--alpha-max": ("alpha max",),
    "--ramp": ("ramp",), "--size": ("window size",), "--stop-after": ("stop-after", "stop after"),
    "--levels": ("levels", "level"), "--frame": ("frame",), "--format": ("format",),
    "DF": ("degrees of freedom",), "P": ("probability",), "K": ("number of means", "means"),
    "Q": ("quantile",),
}
FILE_LIKE = re.compile(r"\.(bvh|toml|tsv|csv|json|npy|npz|pt|mp4|png|svg)$|/$")


def case(group, name, argv, setup=None, expect="error", names=(), line=False, check=None,
         protect=(), mutable=(), timeout=None, scan_stdout=False, nan_scan=True, hold_lock=None,
         note="", ok_rc=(0,), vague_if=None):
    """One case. argv: list of str with {c} (the case folder) and {b} (the base workspace).
    setup(c, b): prepares the case folder. expect: "error", "ok" or "any".
    names: strings one of which a clear error message names (file, option, key or value).
    line: a text input: the message must also give a line number >= 1 (file:LINE).
    check(res) -> None or the reason it failed. protect: extra paths that must not change.
    mutable: globs (relative to {c}) that may change although named on the command line."""
    names = list(names)
    for n in list(names):
        names += [x for x in SYNONYMS.get(n, ()) if x not in names]
    CASES.append(dict(group=group, name=name, argv=argv, setup=setup, expect=expect, ok_rc=tuple(ok_rc),
                      vague_if=vague_if,
                      names=tuple(names), line=line, check=check, protect=tuple(protect),
                      mutable=tuple(mutable), timeout=timeout, scan_stdout=scan_stdout,
                      nan_scan=nan_scan, hold_lock=hold_lock, note=note))


def cp(src, dst):
    dst = Path(dst)
    dst.parent.mkdir(parents=True, exist_ok=True)
    if Path(src).is_dir():
        shutil.copytree(src, dst, symlinks=True)
    else:
        shutil.copy2(src, dst)


def mkfifo(p):
    Path(p).parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(p)


def mkdev(p, kind="full"):
    """A character device node like /dev/full (1,7) or /dev/null (1,3) inside the case folder,
    so a command that replaces its output never touches the real /dev; a symlink to the real
    device when mknod is not permitted."""
    minor = {"full": 7, "null": 3}[kind]
    Path(p).parent.mkdir(parents=True, exist_ok=True)
    try:
        os.mknod(p, 0o666 | stat.S_IFCHR, os.makedev(1, minor))
    except (PermissionError, OSError):
        os.symlink("/dev/" + kind, p)


# ---- BVH material


def bvh_text():
    return RUN_BVH.read_text()


def bvh_parts(t):
    """(header up to and incl. 'Frame Time' line, list of motion lines)"""
    lines = t.splitlines(keepends=True)
    i = next(k for k, l in enumerate(lines) if l.strip().startswith("Frame Time"))
    return "".join(lines[: i + 1]), lines[i + 1:]


def bvh_line_no(t, pred):
    for k, l in enumerate(t.splitlines(), 1):
        if pred(l):
            return k
    return None


def bvh_set_value(tok, row=5, col=7):
    def mut(t):
        head, rows = bvh_parts(t)
        vals = rows[row].split()
        vals[col] = tok
        rows[row] = " ".join(vals) + "\n"
        return head + "".join(rows)
    return mut


def bvh_header_sub(old, new, count=1):
    def mut(t):
        head, rows = bvh_parts(t)
        assert old in head, old
        return head.replace(old, new, count) + "".join(rows)
    return mut


BVH_NAME = "dataset-1_run_normal_001.bvh"


def bvh_case(name, mutate, expect="error", line=False, extra_argv=(), names=None, binary=False,
             note="", timeout=None, check=None):
    """dataset build of one mutated copy of a Bandai take (with its label JSON)."""
    def setup(c, b):
        t = RUN_BVH.read_bytes() if binary else bvh_text()
        data = mutate(t)
        wbytes(c / "in" / BVH_NAME, data)
        cp(RUN_JSON, c / "in" / RUN_JSON.name)
    case("dataset build", name, ["dataset", "build", "in", "--out", "{c}/out.npz", *extra_argv],
         setup=setup, expect=expect, line=line, names=names or (BVH_NAME,), note=note,
         timeout=timeout, check=check)


def define_cases():
    E = "error"
    # ============================== dataset build: BVH files
    bvh_case("empty BVH (0 bytes)", lambda t: "")
    bvh_case("only HIERARCHY", lambda t: "HIERARCHY\n", line=True)
    bvh_case("truncated in HIERARCHY", lambda t: t[: t.find("MOTION") // 2], line=True)
    bvh_case("truncated mid MOTION line", lambda t: t[: len(t) // 2], expect="any", line=True,
             note="a take cut in a frame line: an error at that line, or the whole frames only")
    bvh_case("truncated right after MOTION", lambda t: t[: t.find("MOTION") + 7], line=True)
    bvh_case("binary garbage", lambda t: bytes((i * 7919 + 13) % 256 for i in range(4096)),
             binary=True, line=True)
    bvh_case("NUL bytes in a frame line",
             lambda t: (lambda h, r: h + "".join(r[:5] + [r[5].replace(" ", " \x00\x00 ", 1)] + r[6:]))(*bvh_parts(t)),
             line=True)
    for tok in ("1e308", "nan", "inf", "-inf", "1e999", "-1e999", "NaN", "0x1p3", "abc", "1.2.3",
                "", "--1"):
        label = tok if tok else "(missing)"
        bvh_case("frame value %s" % label, bvh_set_value(tok) if tok else
                 (lambda t: (lambda h, r: h + "".join(r[:5] + [" ".join(r[5].split()[:-1]) + "\n"]
                                                        + r[6:]))(*bvh_parts(t))),
                 line=True, names=(BVH_NAME,))
    bvh_case("a frame line with an extra value",
             lambda t: (lambda h, r: h + "".join(r[:5] + [r[5].rstrip("\n") + " 1.0\n"] + r[6:]))(*bvh_parts(t)),
             line=True)
    bvh_case("root position 1e30 (finite, absurd)", bvh_set_value("1e30", col=0), expect="any",
             line=True, note="finite but absurd: an error, or a dataset without NaN/inf")
    bvh_case("Frames: larger than the lines present",
             lambda t: re.sub(r"Frames:\s*\d+", "Frames: 1000000", t), line=True)
    bvh_case("Frames: 0", lambda t: re.sub(r"Frames:\s*\d+", "Frames: 0", t), line=True)
    bvh_case("Frames: -5", lambda t: re.sub(r"Frames:\s*\d+", "Frames: -5", t), line=True)
    bvh_case("Frames: 2^64", lambda t: re.sub(r"Frames:\s*\d+", "Frames: 18446744073709551616", t), line=True)
    bvh_case("Frames: fewer than the lines present",
             lambda t: re.sub(r"Frames:\s*\d+", "Frames: 10", t), expect="any", line=True)
    for ft in ("0", "-0.01", "nan", "inf", "1e-300", "1e308", "abc"):
        bvh_case("Frame Time: %s" % ft, lambda t, ft=ft: re.sub(r"Frame Time:\s*\S+", "Frame Time: " + ft, t),
                 line=True, timeout=60)
    bvh_case("OFFSET nan", bvh_header_sub("OFFSET", "OFFSET nan nan nan #", 2), line=True)
    bvh_case("OFFSET 1e308",
             lambda t: re.sub(r"(JOINT[^\n]*\n\s*\{\s*\n\s*OFFSET)[^\n]*", r"\1 1e308 1e308 1e308", t, 1),
             line=True)
    bvh_case("CHANNELS count 7 for 6 names", lambda t: t.replace("CHANNELS 6", "CHANNELS 7", 1), line=True)
    bvh_case("CHANNELS 0", lambda t: re.sub(r"CHANNELS \d+[^\n]*", "CHANNELS 0", t, 1), line=True,
             expect="any")
    bvh_case("CHANNELS -1", lambda t: re.sub(r"CHANNELS \d+", "CHANNELS -1", t, 1), line=True)
    bvh_case("CHANNELS 99999999999", lambda t: re.sub(r"CHANNELS \d+", "CHANNELS 99999999999", t, 1), line=True)
    bvh_case("unknown channel name", lambda t: re.sub(r"Zrotation", "Wrotation", t, 1), line=True)
    bvh_case("missing closing brace",
             lambda t: (lambda h, r: h[: h.rfind("}")] + h[h.rfind("}") + 1:] + "".join(r))(*bvh_parts(t)),
             line=True)
    bvh_case("extra closing brace", lambda t: t.replace("MOTION", "}\nMOTION", 1), line=True)
    bvh_case("duplicated joint name",
             lambda t: re.sub(r"JOINT (\S+)", "JOINT Hips", t, 1), expect="any", line=True)

    def deep(t, depth=60000):
        s = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        s += "JOINT j\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" * depth
        s += "End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * (depth + 1)
        n = 6 + 3 * depth
        return s + "MOTION\nFrames: 1\nFrame Time: 0.0166667\n" + " ".join(["0"] * n) + "\n"
    bvh_case("60,000 nested joints", deep, expect="any", timeout=60,
             note="a recursive parser must not overflow the stack")
    bvh_case("one 2 MB line", lambda t: t.replace("MOTION", "MOTION" + " " * 10 + "x" * (2 << 20), 1), line=True)
    bvh_case("CR-only line endings", lambda t: t.replace("\n", "\r"), expect="any", line=True,
             note="'line 0 for CR-only BVH'; fine if it reads, else a real line number")
    bvh_case("CRLF line endings", lambda t: t.replace("\n", "\r\n"), expect="ok")
    bvh_case("tabs for spaces", lambda t: t.replace(" ", "\t"), expect="ok")
    bvh_case("UTF-8 BOM", lambda t: "\ufeff" + t, expect="any", line=True)
    bvh_case("UTF-16 file", lambda t: t.encode("utf-16"), binary=False, line=True)
    bvh_case("a 1-frame take", lambda t: (lambda h, r: re.sub(r"Frames:\s*\d+", "Frames: 1", h) + r[0])(*bvh_parts(t)),
             expect="any", line=True)
    bvh_case("a 2-frame take", lambda t: (lambda h, r: re.sub(r"Frames:\s*\d+", "Frames: 2", h) + "".join(r[:2]))(*bvh_parts(t)),
             expect="any", line=True)
    bvh_case("all-zero motion", lambda t: (lambda h, r: h + "".join(" ".join("0" for _ in l.split()) + "\n" for l in r))(*bvh_parts(t)),
             expect="any")
    case("dataset build", "input does not exist", ["dataset", "build", "nothere.bvh", "--out", "out.npz"],
         names=("nothere.bvh",))
    case("dataset build", "empty folder", ["dataset", "build", "in", "--out", "out.npz"],
         setup=lambda c, b: (c / "in").mkdir(), names=("in",))
    case("dataset build", "a folder named x.bvh", ["dataset", "build", "in", "--out", "out.npz"],
         setup=lambda c, b: (c / "in" / "x.bvh").mkdir(parents=True), names=("in", "x.bvh"))
    case("dataset build", "input is a fifo", ["dataset", "build", "in/take.bvh", "--out", "out.npz"],
         setup=lambda c, b: mkfifo(c / "in" / "take.bvh"), names=("take.bvh",), timeout=30)
    case("dataset build", "a fifo inside a folder", ["dataset", "build", "in", "--out", "out.npz"],
         setup=lambda c, b: (cp(RUN_BVH, c / "in" / BVH_NAME), mkfifo(c / "in" / "z.bvh")),
         expect="any", names=("z.bvh",), timeout=30)
    case("dataset build", "input is /dev/zero", ["dataset", "build", "/dev/zero", "--out", "out.npz"],
         names=("/dev/zero",), timeout=30)
    case("dataset build", "--out names the input BVH", ["dataset", "build", "in/" + BVH_NAME, "--out", "in/" + BVH_NAME],
         setup=lambda c, b: cp(RUN_BVH, c / "in" / BVH_NAME), names=(BVH_NAME, "--out"),
         protect=("in/" + BVH_NAME,))
    case("dataset build", "--out a /dev/full node", ["dataset", "build", "{b}/bvh", "--out", "full"],
         setup=lambda c, b: mkdev(c / "full"), names=("full",), protect=("full",))
    case("dataset build", "--out a symlink to /dev/full", ["dataset", "build", "{b}/bvh", "--out", "full"],
         setup=lambda c, b: os.symlink("/dev/full", c / "full"), names=("full",), protect=("full",))
    case("dataset build", "--out a fifo", ["dataset", "build", "{b}/bvh", "--out", "f.npz"],
         setup=lambda c, b: mkfifo(c / "f.npz"), names=("f.npz",), protect=("f.npz",), timeout=30)
    case("dataset build", "--out a non-empty folder", ["dataset", "build", "{b}/bvh", "--out", "d"],
         setup=lambda c, b: wbytes(c / "d" / "keep.txt", "keep"), names=("d",), protect=("d",))
    case("dataset build", "--out in a missing folder", ["dataset", "build", "{b}/bvh", "--out", "no/such/out.npz"],
         expect="any", names=("no/such",))
    case("dataset build", "--out an existing dataset (replaced)", ["dataset", "build", "{b}/bvh", "--out", "old.npz"],
         setup=lambda c, b: cp(b / "ds.npz", c / "old.npz"), expect="ok")
    case("dataset build", "--out empty string", ["dataset", "build", "{b}/bvh", "--out", ""], names=("--out",))
    for v in ("nan", "-1", "1", "inf", "0.995"):
        case("dataset build", "--test-fraction %s" % v,
             ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--test-fraction", v], names=("--test-fraction",))
    for opt, v in (("--window", "0"), ("--window", "-1"), ("--window", "18446744073709551616"),
                   ("--window", "1e308"), ("--hop", "0"), ("--hop", "99999999999"),
                   ("--seed", "-1"), ("--seed", "18446744073709551616"), ("--seed", "nan"),
                   ("--threads", "-1"), ("--threads", "18446744073709551616")):
        case("dataset build", "%s %s" % (opt, v), ["dataset", "build", "{b}/bvh", "--out", "o.npz", opt, v],
             names=(opt,))
    case("dataset build", "--window 1", ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--window", "1"],
         expect="any", names=("--window",))
    case("dataset build", "--window 100000 (every take padded)",
         ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--window", "100000"], expect="any",
         names=("--window",), timeout=60)
    case("dataset build", "--hop larger than a take", ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--hop", "100000"],
         expect="any", names=("--hop",))
    case("dataset build", "--threads 0", ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--threads", "0"],
         expect="any", names=("--threads",))
    case("dataset build", "--label regex with a bad pattern",
         ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--label", "regex", "--label-regex", "(("],
         names=("--label-regex", "(("))
    case("dataset build", "--label regex without a group",
         ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--label", "regex", "--label-regex", "run"],
         names=("--label-regex", "group", "'run'"))
    case("dataset build", "--label regex without --label-regex",
         ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--label", "regex"], names=("--label-regex",))
    case("dataset build", "--label-regex that matches nothing",
         ["dataset", "build", "{b}/bvh", "--out", "o.npz", "--label", "regex", "--label-regex", "(zzz)"],
         names=("--label-regex", "zzz", BVH_NAME, ".bvh"))
    for nm, js in (("malformed", "{"), ("an array", "[1, 2]"), ("without the label key", "{}"),
                   ("a number label", '{"content": 5, "style": 1}'), ("empty", "")):
        case("dataset build", "label JSON %s" % nm,
             ["dataset", "build", "in", "--out", "o.npz", "--label", "bandai-json"],
             setup=lambda c, b, js=js: (cp(RUN_BVH, c / "in" / BVH_NAME), wbytes(c / "in" / RUN_JSON.name, js)),
             names=(RUN_JSON.name,))

    # ---- joint maps
    cc_toml = (CC_DIR / "cc-rig.toml").read_text()

    def jm_case(name, text, expect=E, line=True, names=("map.toml",)):
        case("dataset build", "joint map: " + name,
             ["dataset", "build", str(CC_DIR / "002_03.bvh"), "--joint-map", "map.toml", "--out", "o.npz"],
             setup=lambda c, b: wbytes(c / "map.toml", text), expect=expect, line=line, names=names)
    for v in ("nan", "inf", "-inf", "0", "-1", "1e308", "1e-308", '"0.01"'):
        jm_case("scale = %s" % v, cc_toml.replace("scale = 0.01", "scale = " + v))
    jm_case("missing Hips", re.sub(r"\nHips[^\n]*", "", cc_toml), line=False, names=("map.toml", "Hips"))
    jm_case("typo'd key", cc_toml.replace("LeftLeg ", "LeftLegg "), names=("map.toml", "LeftLegg"))
    jm_case("duplicated key", cc_toml + 'Hips = "CC_Base_Hip"\n', names=("map.toml", "Hips"))
    jm_case("duplicated table", cc_toml + '[joints]\n', names=("map.toml", "joints"))
    jm_case('up = "x"', cc_toml.replace('up = "y"', 'up = "x"'), names=("map.toml", "up"))
    jm_case("unknown top-level key", cc_toml.replace("name =", "nmae =", 1), names=("map.toml", "nmae"))
    jm_case("a joint the BVH lacks", cc_toml.replace('"CC_Base_Head"', '"NoSuchJoint"'), line=False,
            names=("NoSuchJoint",))
    jm_case("binary", "\x00\x01\x02garbage\xff", names=("map.toml",))
    jm_case("empty", "", line=False, names=("map.toml",))
    jm_case("CR-only line endings", cc_toml.replace("\n", "\r"), expect="any")
    jm_case("unterminated string", cc_toml.replace('"CC_Base_Hip"', '"CC_Base_Hip'), names=("map.toml",))
    case("dataset build", "joint map: file missing",
         ["dataset", "build", str(CC_DIR / "002_03.bvh"), "--joint-map", "nomap.toml", "--out", "o.npz"],
         names=("nomap.toml",))
    case("dataset build", "joint map: a folder",
         ["dataset", "build", str(CC_DIR / "002_03.bvh"), "--joint-map", "d.toml", "--out", "o.npz"],
         setup=lambda c, b: (c / "d.toml").mkdir(), names=("d.toml",))
    case("dataset build", "joint map: built-in name typo",
         ["dataset", "build", "{b}/bvh", "--joint-map", "bandai-namko", "--out", "o.npz"], names=("bandai-namko",))
    case("dataset build", "joint map: wrong rig (cmu on Bandai)",
         ["dataset", "build", "{b}/bvh", "--joint-map", "cmu", "--out", "o.npz"], names=("cmu", ".bvh"))

    # ============================== dataset info / corrupt datasets
    ds_bad = dataset_variants()
    for nm, (fn, nms) in ds_bad.items():
        case("dataset info", "dataset " + nm, ["dataset", "info", "bad.npz"],
             setup=lambda c, b, fn=fn: fn(b / "ds.npz", c / "bad.npz"),
             expect="any" if nm == "meta skeleton joint renamed" else vexp(nm), names=("bad.npz",) + nms)
    case("dataset info", "a folder", ["dataset", "info", "d.npz"], setup=lambda c, b: (c / "d.npz").mkdir(),
         names=("d.npz",))
    case("dataset info", "a fifo", ["dataset", "info", "f.npz"], setup=lambda c, b: mkfifo(c / "f.npz"),
         names=("f.npz",), timeout=30)
    case("dataset info", "missing file", ["dataset", "info", "none.npz"], names=("none.npz",))
    case("dataset info", "a BVH file", ["dataset", "info", str(RUN_BVH)], names=(BVH_NAME,))
    case("dataset info", "valid (0 test clips)", ["dataset", "info", "{b}/ds0.npz"], expect="ok", scan_stdout=True)

    # ============================== train
    T = ["train", "--epochs", "1", "--channels", "4", "4", "4", "--final-channels", "4", "--latent", "8",
         "--threads", "1"]
    for nm in ("NaN in clips", "inf in clips", "NaN in mean", "std 0", "std NaN", "clips wrong shape",
               "truncated", "meta.json an array", "labels out of range", "split value 7",
               "clips.npy a directory member"):
        fn, nms = ds_bad[nm]
        case("train", "dataset " + nm, T + ["--dataset", "bad.npz", "--out", "m.pt"],
             setup=lambda c, b, fn=fn: fn(b / "ds.npz", c / "bad.npz"), expect=vexp(nm), names=("bad.npz",) + nms)
    for opt, v in (("--lr", "-1"), ("--lr", "nan"), ("--lr", "1e308"),
                   ("--epochs", "-1"), ("--epochs", "18446744073709551616"), ("--epochs", "1e308"),
                   ("--batch", "1"), ("--latent", "0"), ("--latent", "100000000"), ("--final-channels", "0"),
                   ("--weight-decay", "nan"), ("--noise", "-1"), ("--alpha-max", "nan"), ("--ramp", "-1"),
                   ("--warmup", "-1"), ("--clip-grad", "nan"), ("--velocity-weight", "inf"), ("--threads", "-1"),
                   ("--seed", "-1")):
        argv = list(T)
        if opt in argv:
            i = argv.index(opt)
            argv[i + 1] = v
        else:
            argv += [opt, v]
        case("train", "%s %s" % (opt, v), argv + ["--dataset", "{b}/ds.npz", "--out", "m.pt"], names=(opt,),
             timeout=60)
    case("train", "--channels 0 0 0", ["train", "--epochs", "1", "--channels", "0", "0", "0", "--dataset", "{b}/ds.npz",
                                       "--out", "m.pt"], names=("--channels",))
    case("train", "--channels -4 4 4", ["train", "--epochs", "1", "--channels", "-4", "4", "4", "--dataset",
                                        "{b}/ds.npz", "--out", "m.pt"], names=("--channels",))
    case("train", "--epochs 0", T[:1] + ["--epochs", "0"] + T[3:] + ["--dataset", "{b}/ds.npz", "--out", "m.pt"],
         expect="any", names=("--epochs",))
    case("train", "--out names the dataset", T + ["--dataset", "ds.npz", "--out", "ds.npz"],
         setup=lambda c, b: cp(b / "ds.npz", c / "ds.npz"), names=("ds.npz", "--out"), protect=("ds.npz",))
    case("train", "--out is a folder", T + ["--dataset", "{b}/ds.npz", "--out", "d"],
         setup=lambda c, b: (c / "d").mkdir(), names=("d",), protect=("d",))
    case("train", "--out a /dev/full node", T + ["--dataset", "{b}/ds.npz", "--out", "full"],
         setup=lambda c, b: mkdev(c / "full"), names=("full",), protect=("full",))
    case("train", "--out a fifo", T + ["--dataset", "{b}/ds.npz", "--out", "f.pt"],
         setup=lambda c, b: mkfifo(c / "f.pt"), names=("f.pt",), protect=("f.pt",), timeout=30)
    case("train", "resume the usual way (--resume m.last.pt --out m.pt)",
         ["train", "--epochs", "2", "--threads", "1", "--dataset", "{b}/ds.npz", "--resume", "m.last.pt", "--out",
          "m.pt"], setup=lambda c, b: cp(b / "m.last.pt", c / "m.last.pt"), expect="ok", mutable=("m.last.pt",),
         check=check_train_ok)
    case("train", "--out names the --resume file",
         ["train", "--epochs", "2", "--threads", "1", "--dataset", "{b}/ds.npz", "--resume", "r.pt", "--out", "r.pt"],
         setup=lambda c, b: cp(b / "m.last.pt", c / "r.pt"), names=("r.pt",), protect=("r.pt",))
    case("train", "--resume missing", T + ["--dataset", "{b}/ds.npz", "--resume", "none.pt", "--out", "m.pt"],
         names=("none.pt",))
    case("train", "--resume truncated", ["train", "--epochs", "2", "--dataset", "{b}/ds.npz", "--resume", "t.pt",
                                         "--out", "m.pt"],
         setup=lambda c, b: wbytes(c / "t.pt", (b / "m.last.pt").read_bytes()[:50000]), names=("t.pt",))
    case("train", "--resume the dataset file", ["train", "--epochs", "2", "--dataset", "{b}/ds.npz", "--resume",
                                                "{b}/ds.npz", "--out", "m.pt"], names=("ds.npz",))
    case("train", "--resume on another dataset", ["train", "--epochs", "2", "--dataset", "{b}/ds0.npz", "--resume",
                                                  "{b}/m.last.pt", "--out", "m.pt"],
         names=("ds0.npz", "fingerprint", "m.last.pt"))
    case("train", "--resume at an epoch already done (epochs 1)",
         ["train", "--epochs", "1", "--dataset", "{b}/ds.npz", "--resume", "{b}/m.last.pt", "--out", "m.pt"],
         expect="any", names=("--epochs", "m.last.pt"))
    case("train", "dataset with no test clips", T + ["--dataset", "{b}/ds0.npz", "--out", "m.pt"], expect="any",
         names=("ds0.npz", "test"),
         check=lambda r: "reports a test error of 0.0 mm although the dataset has no test clips"
         if "(0.0 mm)" in r["out"] else None)
    case("train", "dataset with no training clips", T + ["--dataset", "{b}/dsall.npz", "--out", "m.pt"],
         names=("dsall.npz", "train"))
    case("train", "dataset missing", T + ["--dataset", "none.npz", "--out", "m.pt"], names=("none.npz",))
    case("train", "stale temp file beside --out", T + ["--dataset", "{b}/ds.npz", "--out", "m.pt"],
         setup=lambda c, b: wbytes(c / "m.pt.tmp-999999", "stale"), expect="ok",
         check=lambda r: check_train_ok(r, allow=("m.pt.tmp-999999",)))
    case("train", "valid tiny run (model finite, no temp files)", T + ["--dataset", "{b}/ds.npz", "--out", "m.pt"],
         expect="ok", check=check_train_ok)

    # ============================== model readers: sample / encode / interpolate / evaluate
    models = model_variants()
    for nm, (fn, nms) in models.items():
        setup = (lambda c, b, fn=fn: fn(b / "m.pt", c / "bad.pt"))
        case("sample", "model " + nm, ["sample", "-m", "bad.pt", "--n", "1", "--out", "s"], setup=setup,
             expect=vexp(nm), names=("bad.pt",) + nms)
        if nm in ("tensor storage truncated", "meta.json an array", "latent size differs from weights",
                  "NaN weight", "mean NaN"):
            case("encode", "model " + nm, ["encode", "-m", "bad.pt", "-d", "{b}/ds.npz", "--out", "e.npz"],
                 setup=setup, expect=vexp(nm), names=("bad.pt",) + nms)
            case("interpolate", "model " + nm, ["interpolate", "-m", "bad.pt", "-d", "{b}/ds.npz", "--a", "0",
                                                 "--b", "1", "--out", "i"], setup=setup, expect=vexp(nm), names=("bad.pt",) + nms)
            case("evaluate", "model " + nm, ["evaluate", "-m", "bad.pt", "-d", "{b}/ds.npz"], setup=setup,
                 expect=vexp(nm), names=("bad.pt",) + nms, scan_stdout=True)
    S = ["sample", "-m", "{b}/m.pt"]
    for opt, v in (("--n", "0"), ("--n", "18446744073709551616"), ("--seed", "-1"),
                   ("--seed", "18446744073709551616"), ("--seed", "nan"), ("--sampling", "posterior")):
        case("sample", "%s %s" % (opt, v), S + [opt, v, "--out", "s"], names=(opt,))
    case("sample", "--seed 2^64-1 (valid)", S + ["--n", "1", "--seed", "18446744073709551615", "--out", "s"], expect="ok")
    case("sample", "--out a stimulus set (even with --force)", S + ["--n", "1", "--out", "st", "--force"],
         setup=lambda c, b: cp(b / "st", c / "st"), names=("st", "stimulus set"), protect=("st",))
    case("sample", "--out a stimulus set without manifest.json but with its protocol.toml",
         S + ["--n", "1", "--out", "st", "--force"],
         setup=lambda c, b: (cp(b / "st", c / "st"), os.unlink(c / "st" / "manifest.json")), expect="any",
         names=("st",), protect=("st",))
    case("sample", "--out a non-empty folder", S + ["--n", "1", "--out", "d"],
         setup=lambda c, b: wbytes(c / "d" / "x.txt", "keep"), names=("d",), protect=("d",))
    case("sample", "--out non-empty with --force keeps other files", S + ["--n", "1", "--out", "d", "--force"],
         setup=lambda c, b: wbytes(c / "d" / "x.txt", "keep"), expect="ok", protect=("d/x.txt",))
    case("sample", "--out a file", S + ["--n", "1", "--out", "f"], setup=lambda c, b: wbytes(c / "f", "keep"),
         names=("f",), protect=("f",))
    case("sample", "--out a /dev/full node", S + ["--n", "1", "--out", "full"], setup=lambda c, b: mkdev(c / "full"),
         names=("full",), protect=("full",))
    case("sample", "--out under /dev/full", S + ["--n", "1", "--out", "/dev/full/x"], names=("/dev/full",))
    case("sample", "--out the model file", S + ["--n", "1", "--out", "{b}/m.pt"], names=("m.pt",))
    case("sample", "--sampling aggregate with a NaN dataset", S + ["--n", "1", "--sampling", "aggregate", "-d", "bad.npz",
                                                                   "--out", "s"],
         setup=lambda c, b: ds_bad["NaN in clips"][0](b / "ds.npz", c / "bad.npz"), names=("bad.npz",))
    case("sample", "--sampling aggregate with another dataset", S + ["--n", "1", "--sampling", "aggregate", "-d",
                                                                     "{b}/ds120.npz", "--out", "s"],
         names=("ds120.npz", "120"))
    case("sample", "valid (output finite)", S + ["--n", "2", "--out", "s"], expect="ok")

    EN = ["encode", "-m", "{b}/m.pt"]
    case("encode", "--out names the model (copy here)", ["encode", "-m", "m.pt", "-d", "{b}/ds.npz", "--out", "m.pt"],
         setup=lambda c, b: cp(b / "m.pt", c / "m.pt"), names=("m.pt", "--out"), protect=("m.pt",))
    case("encode", "--out names the dataset", ["encode", "-m", "{b}/m.pt", "-d", "ds.npz", "--out", "ds.npz"],
         setup=lambda c, b: cp(b / "ds.npz", c / "ds.npz"), names=("ds.npz", "--out"), protect=("ds.npz",))
    case("encode", "--out a folder", EN + ["-d", "{b}/ds.npz", "--out", "d"], setup=lambda c, b: (c / "d").mkdir(),
         names=("d",), protect=("d",))
    case("encode", "--out a fifo", EN + ["-d", "{b}/ds.npz", "--out", "f.npz"], setup=lambda c, b: mkfifo(c / "f.npz"),
         names=("f.npz",), protect=("f.npz",), timeout=30)
    case("encode", "--out a /dev/full node", EN + ["-d", "{b}/ds.npz", "--out", "full"],
         setup=lambda c, b: mkdev(c / "full"), names=("full",), protect=("full",))
    for nm in ("NaN in clips", "NaN in mean", "std 0", "clips wrong shape", "truncated"):
        fn, nms = ds_bad[nm]
        case("encode", "dataset " + nm, EN + ["-d", "bad.npz", "--out", "e.npz"],
             setup=lambda c, b, fn=fn: fn(b / "ds.npz", c / "bad.npz"), expect=vexp(nm), names=("bad.npz",) + nms)
    case("encode", "dataset of another window", EN + ["-d", "{b}/ds120.npz", "--out", "e.npz"],
         names=("ds120.npz", "120"))
    case("encode", "valid (output finite)", EN + ["-d", "{b}/ds.npz", "--out", "e.npz"], expect="ok")

    I = ["interpolate", "-m", "{b}/m.pt", "-d", "{b}/ds.npz"]
    for nm, extra, nms in (("--a -1", ["--a", "-1", "--b", "1"], ("--a", "-1")),
                           ("--a past the end", ["--a", "99999", "--b", "1"], ("--a", "99999")),
                           ("--b nan", ["--a", "0", "--b", "nan"], ("--b",)),
                           ("--a 2^64", ["--a", "18446744073709551616", "--b", "1"], ("--a",)),
                           ("--steps 0", ["--a", "0", "--b", "1", "--steps", "0"], ("--steps",)),
                           ("--steps 1", ["--a", "0", "--b", "1", "--steps", "1"], ("--steps",)),
                           ("--steps -1", ["--a", "0", "--b", "1", "--steps", "-1"], ("--steps",)),
                           ("--steps 1001", ["--a", "0", "--b", "1", "--steps", "1001"], ("--steps",)),
                           ("--steps 10000", ["--a", "0", "--b", "1", "--steps", "10000"], ("--steps",)),
                           ("--steps 2^64", ["--a", "0", "--b", "1", "--steps", "18446744073709551616"], ("--steps",))):
        case("interpolate", nm, I + extra + ["--out", "i"], names=nms, timeout=60)
    case("interpolate", "--a equals --b", I + ["--a", "1", "--b", "1", "--steps", "3", "--out", "i"], expect="any",
         names=("--a", "--b"))
    case("interpolate", "--out a stimulus set with --force", I + ["--a", "0", "--b", "1", "--out", "st", "--force"],
         setup=lambda c, b: cp(b / "st", c / "st"), names=("st", "stimulus set"), protect=("st",))
    case("interpolate", "--out a non-empty folder", I + ["--a", "0", "--b", "1", "--out", "d"],
         setup=lambda c, b: wbytes(c / "d" / "x.txt", "keep"), names=("d",), protect=("d",))
    case("interpolate", "dataset of another window", ["interpolate", "-m", "{b}/m.pt", "-d", "{b}/ds120.npz", "--a",
                                                      "0", "--b", "1", "--out", "i"], names=("ds120.npz", "120"))
    case("interpolate", "dataset with NaN clips", ["interpolate", "-m", "{b}/m.pt", "-d", "bad.npz", "--a", "0", "--b",
                                                   "1", "--out", "i"],
         setup=lambda c, b: ds_bad["NaN in clips"][0](b / "ds.npz", c / "bad.npz"), names=("bad.npz",))
    case("interpolate", "valid 1000 steps", I + ["--a", "0", "--b", "1", "--steps", "1000", "--out", "i"],
         expect="ok", timeout=90)

    EV = ["evaluate", "-m", "{b}/m.pt"]
    for opt, v in (("--k", "0"), ("--k", "1001"), ("--k", "-1"), ("--k", "nan")):
        case("evaluate", "%s %s" % (opt, v), EV + ["-d", "{b}/ds.npz", opt, v], names=(opt,))
    case("evaluate", "--k larger than the training clips", EV + ["-d", "{b}/ds.npz", "--k", "1000"], expect="any",
         names=("--k",), scan_stdout=True)
    case("evaluate", "dataset with no test clips", EV + ["-d", "{b}/ds0.npz"], expect="any",
         names=("ds0.npz", "test"), scan_stdout=True)
    case("evaluate", "--all-clips on another rig's dataset", EV + ["-d", "{b}/dscc.npz", "--all-clips"], expect="any",
         names=("dscc.npz",), scan_stdout=True)
    for nm in ("NaN in clips", "std 0", "clips wrong shape", "split value 7", "labels out of range"):
        fn, nms = ds_bad[nm]
        case("evaluate", "dataset " + nm, EV + ["-d", "bad.npz"],
             setup=lambda c, b, fn=fn: fn(b / "ds.npz", c / "bad.npz"), expect=vexp(nm), names=("bad.npz",) + nms, scan_stdout=True)
    case("evaluate", "dataset of another window", EV + ["-d", "{b}/ds120.npz"], names=("ds120.npz", "120"))
    case("evaluate", "dataset whose skeleton names a joint differently", EV + ["-d", "bad.npz"],
         setup=lambda c, b: ds_bad["meta skeleton joint renamed"][0](b / "ds.npz", c / "bad.npz"),
         names=("LeftFootX",))
    case("evaluate", "valid (JSON finite)", EV + ["-d", "{b}/ds.npz"], expect="ok", scan_stdout=True,
         check=lambda r: None if _is_json(r["stdout"]) else "stdout is not JSON")

    # ============================== stimuli build
    stimuli_cases()
    render_cases()
    figure_cases()
    run_cases()
    analyze_cases()
    stats_cases()

    # ============================== top level / demo
    case("natlab", "unknown subcommand", ["frobnicate"], names=("frobnicate",))
    case("natlab", "unknown option", ["sample", "--frobnicate", "--out", "s"], names=("--frobnicate",))
    case("natlab", "no arguments", [], expect="any", names=("SUBCOMMAND", "subcommand"))
    case("demo", "--participants 0", ["demo", "--participants", "0", "--out", "d"], names=("--participants",))
    case("demo", "--participants 51", ["demo", "--participants", "51", "--out", "d"], names=("--participants",))
    case("demo", "--out a file", ["demo", "--out", "f"], setup=lambda c, b: wbytes(c / "f", "keep"), names=("f",),
         protect=("f",), timeout=60)
    case("demo", "--out a /dev/full node", ["demo", "--out", "full"], setup=lambda c, b: mkdev(c / "full"),
         names=("full",), protect=("full",), timeout=60)


# corrupt-looking inputs that a reader may accept as they are (then its outputs must be finite)
ANY_VARIANTS = {"std 0", "clips float64"}  # (and, for `dataset info` only, a renamed joint)


def vexp(nm):
    return "any" if nm in ANY_VARIANTS else "error"


def _is_json(s):
    try:
        json.loads(s)
        return True
    except ValueError:
        return False


def check_train_ok(r, allow=()):
    c = r["c"]
    for f in ("m.pt", "m.last.pt", "m.log.csv"):
        if not (c / f).exists():
            return "missing " + f
    tmp = [p.name for p in c.iterdir() if ".tmp" in p.name and p.name not in allow]
    if tmp:
        return "temp files left: " + ", ".join(tmp)
    return None


# ---- corrupt datasets


def dataset_variants():
    """name -> (fn(src, dst), extra names a clear message may give)"""
    def edit_member(member, fn):
        return lambda s, d: npz_edit(s, d, {member: fn})

    def floats(member, fn):
        return edit_member(member, lambda b: npy_edit_floats(b, fn))

    def at(i, v):
        def f(vals, shape):
            vals[i] = v
            return vals, shape
        return f

    def meta(fn):
        def e(b):
            m = json.loads(b)
            r = fn(m)
            return (r if isinstance(r, str) else json.dumps(r)).encode()
        return edit_member("meta.json", e)

    def reshape65(vals, shape):
        n = shape[0] * shape[1]
        return [v for k, v in enumerate(vals) if k % 66 != 65][: n * 65], (shape[0], shape[1], 65)

    def all_value(v):
        return lambda vals, shape: ([v] * len(vals), shape)

    def int_member(member, v):
        def e(b):
            h, data = npy_parse(b)
            code = {"<i4": "i", "|u1": "B", "<i8": "q", "|i1": "b", "<u1": "B"}[h["descr"]]
            a = array.array(code)
            a.frombytes(data)
            a[0] = v
            return npy_make(h["descr"], h["shape"], a.tobytes())
        return edit_member(member, e)
    v = {
        "empty file": (lambda s, d: wbytes(d, b""), ()),
        "truncated": (lambda s, d: wbytes(d, Path(s).read_bytes()[: Path(s).stat().st_size // 2]), ()),
        "not a zip": (lambda s, d: wbytes(d, "hello, world\n" * 10), ()),
        "missing clips member": (lambda s, d: npz_edit(s, d, {"clips.npy": None}), ("clips",)),
        "missing meta.json": (lambda s, d: npz_edit(s, d, {"meta.json": None}), ("meta",)),
        "NaN in clips": (floats("clips.npy", at(1000, float("nan"))), ("clips", "NaN", "nan")),
        "inf in clips": (floats("clips.npy", at(77, float("inf"))), ("clips", "inf")),
        "1e38 in clips": (floats("clips.npy", at(77, 3e38)), ("clips",)),
        "NaN in mean": (floats("mean.npy", at(3, float("nan"))), ("mean",)),
        "std 0": (floats("std.npy", all_value(0.0)), ("std",)),
        "std NaN": (floats("std.npy", at(5, float("nan"))), ("std",)),
        "std negative": (floats("std.npy", all_value(-1.0)), ("std",)),
        "clips wrong shape": (floats("clips.npy", reshape65), ("clips", "65", "shape")),
        "clips shape lies (header says more)": (edit_member("clips.npy", lambda b: (lambda h, dd: npy_make(
            h["descr"], (h["shape"][0] * 2,) + tuple(h["shape"][1:]), dd))(*npy_parse(b))), ("clips",)),
        "clips float64": (edit_member("clips.npy", lambda b: (lambda h, dd: npy_make(
            "<f8", h["shape"], array.array("d", array.array("f", dd)).tobytes()))(*npy_parse(b))), ("clips",)),
        "clips big-endian header": (edit_member("clips.npy", lambda b: (lambda h, dd: npy_make(
            ">f4", h["shape"], dd))(*npy_parse(b))), ("clips", ">f4", "dtype")),
        "clips.npy garbage": (edit_member("clips.npy", b"\x93NUMPY garbage"), ("clips",)),
        "clips.npy a directory member": (lambda s, d: npz_edit(s, d, {"clips.npy": None}, {"clips.npy/": b""}), ("clips",)),
        "labels out of range": (int_member("labels.npy", 99), ("label",)),
        "labels negative": (int_member("labels.npy", -3), ("label",)),
        "split value 7": (int_member("split.npy", 7), ("split",)),
        "meta.json an array": (meta(lambda m: "[1, 2, 3]"), ("meta",)),
        "meta.json not JSON": (meta(lambda m: "{format"), ("meta",)),
        "meta version 2": (meta(lambda m: set_in(m, ["version"], 2)), ("version",)),
        "meta without window": (meta(lambda m: set_in(m, ["window"], KeyError)), ("window",)),
        "meta window 120 vs clips 240": (meta(lambda m: set_in(m, ["window"], 120)), ("window", "120")),
        "meta fps nan": (meta(lambda m: "{" + json.dumps(m)[1:].replace('"fps": 60', '"fps": NaN', 1)), ("fps",)),
        "meta skeleton joint renamed": (meta(lambda m: set_in(m, ["skeleton", "names", 3], "LeftFootX")),
                                        ("LeftFootX", "skeleton")),
        "meta label_names empty": (meta(lambda m: set_in(m, ["label_names"], [])), ("label",)),
        "meta sources index out of range": (meta(lambda m: set_in(m, ["clips", "rows", 0, 0], 9999)
                                                  if isinstance(m.get("clips"), dict) and "rows" in m["clips"] else
                                                  set_in(m, ["sources"], [])), ("source",)),
    }
    return v


# ---- corrupt models


def model_variants():
    def meta(fn):
        return lambda s, d: pt_edit(s, d, {"data.pkl": pt_meta(fn)})

    def nan_weight(b):
        a = array.array("f")
        a.frombytes(b)
        a[0] = float("nan")
        return a.tobytes()
    return {
        "empty file": (lambda s, d: wbytes(d, b""), ()),
        "truncated file": (lambda s, d: wbytes(d, Path(s).read_bytes()[: Path(s).stat().st_size // 2]), ()),
        "not a zip": (lambda s, d: wbytes(d, "not a model\n"), ()),
        "a dataset": (lambda s, d: cp(Path(s).parent / "ds.npz", d), ()),
        "tensor storage truncated": (lambda s, d: pt_edit_largest(s, d, b"\0" * 100), ("data/", "truncated")),
        "tensor storage missing": (lambda s, d: pt_edit_largest(s, d, None), ("data/", "missing")),
        "NaN weight": (lambda s, d: pt_edit_largest(s, d, nan_weight), ("NaN", "nan", "weight", "finite")),
        "meta.json an array": (meta(lambda m: "[1,2]"), ("meta",)),
        "meta not JSON": (meta(lambda m: "{config"), ("meta",)),
        "meta without config": (meta(lambda m: set_in(m, ["config"], KeyError)), ("config",)),
        "config {}": (meta(lambda m: set_in(m, ["config"], {})), ("config",)),
        "latent size differs from weights": (meta(lambda m: set_in(m, ["config", "latent"], 16)), ("latent",)),
        "latent -1": (meta(lambda m: set_in(m, ["config", "latent"], -1)), ("latent",)),
        "window 120 in meta": (meta(lambda m: set_in(m, ["config", "window"], 120)), ("window",)),
        "dims 65 in meta": (meta(lambda m: set_in(m, ["config", "dims"], 65)), ("dims",)),
        "format other": (meta(lambda m: set_in(m, ["format"], "other")), ("format",)),
        "version 2": (meta(lambda m: set_in(m, ["version"], 2)), ("version",)),
        "mean NaN": (meta(lambda m: json.dumps(set_in(m, ["mean", 0], 12345.5)).replace("12345.5", "NaN")),
                     ("mean",)),
        "mean too short": (meta(lambda m: set_in(m, ["mean"], m["mean"][:10])), ("mean",)),
        "std 0": (meta(lambda m: set_in(m, ["std"], [0.0] * len(m["std"]))), ("std",)),
        "skeleton missing": (meta(lambda m: set_in(m, ["skeleton"], KeyError)), ("skeleton",)),
        "fps 0": (meta(lambda m: set_in(m, ["fps"], 0)), ("fps",)),
    }


# ---- stimuli build


def proto(b, extra="", drop=(), sub=()):
    """The tiny protocol of the base workspace, with changes."""
    t = (b / "p.toml").read_text().replace('dataset = "ds.npz"', 'dataset = "%s/ds.npz"' % b).replace(
        'model = "m.pt"', 'model = "%s/m.pt"' % b)
    for d in drop:
        t = re.sub(r"(?m)^%s\s*=.*\n" % re.escape(d), "", t, 1)
    for old, new in sub:
        assert old in t, old
        t = t.replace(old, new, 1)
    return t + extra


def stimuli_cases():
    def pc(name, mutate, expect="error", line=True, names=("p.toml",), timeout=None, check=None):
        case("stimuli build", "protocol: " + name, ["stimuli", "build", "p.toml", "--out", "st"],
             setup=lambda c, b: wbytes(c / "p.toml", mutate(b)), expect=expect, line=line, names=names,
             timeout=timeout, check=check)
    pc("valid tiny protocol", lambda b: proto(b), expect="ok", check=check_set)
    for key, val in (("count", "-1"), ("count", "1e308"), ("count", '"two"'), ("count", "2.5")):
        pc("stimuli.gen.count = %s" % val, lambda b, val=val: proto(b, sub=(("[stimuli.gen]\ncount = 2",
                                                                             "[stimuli.gen]\ncount = " + val),)),
           names=("p.toml", "count"))
    pc("stimuli.gen.count = 0", lambda b: proto(b, sub=(("[stimuli.gen]\ncount = 2", "[stimuli.gen]\ncount = 0"),)),
       expect="any", names=("count",))
    pc("stimuli.orig.count more than the test split", lambda b: proto(b, sub=(("[stimuli.orig]\ncount = 2",
                                                                             "[stimuli.orig]\ncount = 91"),)),
       names=("p.toml:", "orig.count", "91"))
    pc("stimuli.gen.count = 100000", lambda b: proto(b, sub=(("[stimuli.gen]\ncount = 2",
                                                              "[stimuli.gen]\ncount = 100000"),)),
       expect="any", names=("count",), timeout=60)
    pc("typo'd key coutn", lambda b: proto(b, sub=(("[stimuli.gen]\ncount = 2", "[stimuli.gen]\ncoutn = 2"),)),
       names=("coutn",))
    pc("duplicated key", lambda b: proto(b, sub=(("[stimuli.gen]\ncount = 2", "[stimuli.gen]\ncount = 2\ncount = 3"),)),
       names=("count",))
    pc("duplicated table", lambda b: proto(b, extra="\n[stimuli.gen]\ncount = 2\n"), names=("stimuli.gen",))
    pc("unknown table", lambda b: proto(b, extra="\n[stimulus]\ncount = 2\n"), names=("stimulus",))
    pc("unknown top-level key", lambda b: "nmae = 'x'\n" + proto(b), names=("nmae",))
    pc("frames = 120 (dataset has 240)", lambda b: proto(b, sub=(("frames = 240", "frames = 120"),)),
       names=("frames", "120"))
    for key, old, new in (("fps", "fps = 60", "fps = nan"), ("fps", "fps = 60", "fps = 30"),
                          ("seed", "seed = 1", "seed = -1"), ("version", "version = 1", "version = 2"),
                          ("frames", "frames = 240", "frames = 1e308")):
        pc(new, lambda b, old=old, new=new: proto(b, sub=((old, new),)), names=(key,))
    for v in ("nan", "1.5", '"half"'):
        pc("stimuli.bln.weight = %s" % v, lambda b, v=v: proto(b, sub=(("[stimuli.bln]\ncount = 2",
                                                                        "[stimuli.bln]\ncount = 2\nweight = " + v),)),
           names=("weight",))
    pc("stimuli.bln.weight = 0 (edge)", lambda b: proto(b, sub=(("[stimuli.bln]\ncount = 2",
                                                                 "[stimuli.bln]\ncount = 2\nweight = 0"),)),
       expect="any", names=("weight",))
    pc("stimuli.orig.classes unknown", lambda b: proto(b, sub=(("[stimuli.orig]\ncount = 2",
                                                                '[stimuli.orig]\ncount = 2\nclasses = ["dance"]'),)),
       names=("dance", "classes"))
    pc("stimuli.orig.classes wrong type", lambda b: proto(b, sub=(("[stimuli.orig]\ncount = 2",
                                                                   "[stimuli.orig]\ncount = 2\nclasses = [1, 2]"),)),
       names=("classes",))
    pc("stimuli.gen.sampling unknown", lambda b: proto(b, sub=(("[stimuli.gen]\ncount = 2",
                                                                '[stimuli.gen]\ncount = 2\nsampling = "posterior"'),)),
       names=("sampling", "posterior"))
    pc("dataset missing", lambda b: proto(b, sub=(('%s/ds.npz' % b, "none.npz"),)), line=False,
       names=("none.npz",))
    pc("model missing", lambda b: proto(b, sub=(('%s/m.pt' % b, "none.pt"),)), line=False, names=("none.pt",))
    pc("dataset is a folder", lambda b: proto(b, sub=(('%s/ds.npz' % b, str(b)),)), line=False,
       names=("dataset", "base"))
    pc("dataset of another window", lambda b: proto(b, sub=(('%s/ds.npz' % b, "%s/ds120.npz" % b),)), line=False,
       names=("ds120.npz", "120"))
    pc("dataset without test clips", lambda b: proto(b, sub=(('%s/ds.npz' % b, "%s/ds0.npz" % b),)), line=False,
       names=("ds0.npz", "test"))
    case("stimuli build", "protocol: dataset with NaN clips", ["stimuli", "build", "p.toml", "--out", "st"],
         setup=lambda c, b: (dataset_variants()["NaN in clips"][0](b / "ds.npz", c / "bad.npz"),
                             wbytes(c / "p.toml", proto(b, sub=(('%s/ds.npz' % b, "bad.npz"),)))),
         names=("bad.npz",))
    case("stimuli build", "protocol: model with a NaN weight", ["stimuli", "build", "p.toml", "--out", "st"],
         setup=lambda c, b: (model_variants()["NaN weight"][0](b / "m.pt", c / "bad.pt"),
                             wbytes(c / "p.toml", proto(b, sub=(('%s/m.pt' % b, "bad.pt"),)))),
         names=("bad.pt",))
    case("stimuli build", "protocol: model with 1e30 weights (finite, NaN downstream)",
         ["stimuli", "build", "p.toml", "--out", "st"],
         setup=lambda c, b: (pt_edit_largest(b / "m.pt", c / "big.pt", lambda d: f32([1e30] * (len(d) // 4))),
                             wbytes(c / "p.toml", proto(b, sub=(('%s/m.pt' % b, "big.pt"),)))),
         expect="any", names=("big.pt", "finite"))
    for key, val in (("width", "0"), ("width", "63"), ("width", "100000"), ("height", "1e308"), ("samples", "64"),
                     ("bone_width", "nan"), ("background", '"#zzz"'), ("crf", "99"), ("preset", '"warp"'),
                     ("head_marker", '"yes"')):
        pc("render.%s = %s" % (key, val),
           lambda b, key=key, val=val: re.sub(r"(?m)^%s = .*$" % key, "", proto(b)).replace(
               "[render]\n", "[render]\n%s = %s\n" % (key, val)), names=(key,))
    for key, val in (("fov", "nan"), ("fov", "180"), ("distance", "0"), ("projection", '"fisheye"'),
                     ("azimuth", "inf"), ("target_height", "nan")):
        pc("render.camera.%s = %s" % (key, val),
           lambda b, key=key, val=val: proto(b, extra="\n[render.camera]\n%s = %s\n" % (key, val)), names=(key,))
    for key, val in (("contact_height", "nan"), ("speed_smoothing", "0"), ("blend_frames", "1e308"),
                     ("bogus", "1")):
        pc("foot_lock.%s = %s" % (key, val),
           lambda b, key=key, val=val: proto(b, sub=(("[stimuli.gen]", "[stimuli.foot_lock]\nenabled = true\n%s = %s\n"
                                                       "[stimuli.gen]" % (key, val)),)),
           names=(key,), expect="any" if key == "speed_smoothing" else "error")
    pc("binary garbage", lambda b: "\x00\x01garbage\xff\xfe", names=("p.toml",))
    pc("empty file (all defaults: the shipped data and model)", lambda b: "", expect="any", line=False, timeout=120)
    pc("CR-only line endings", lambda b: proto(b).replace("\n", "\r"), expect="any")
    pc("CRLF line endings", lambda b: proto(b).replace("\n", "\r\n"), expect="ok")
    pc("unterminated string", lambda b: proto(b).replace('name = "tiny"', 'name = "tiny'), names=("p.toml",))
    pc("1 MB name", lambda b: proto(b).replace('name = "tiny"', 'name = "%s"' % ("x" * (1 << 20))), expect="any")
    pc("[session] typo (checked by run, not here)", lambda b: proto(b, extra="\n").replace(
        "repetitions = 1", "repetitons = 1"), expect="any", names=("repetitons",))
    case("stimuli build", "protocol missing", ["stimuli", "build", "none.toml", "--out", "st"], names=("none.toml",))
    case("stimuli build", "protocol is a folder", ["stimuli", "build", "d.toml", "--out", "st"],
         setup=lambda c, b: (c / "d.toml").mkdir(), names=("d.toml",))
    case("stimuli build", "protocol is a fifo", ["stimuli", "build", "f.toml", "--out", "st"],
         setup=lambda c, b: mkfifo(c / "f.toml"), names=("f.toml",), timeout=30)

    SB = ["stimuli", "build", "p.toml"]
    wp = (lambda c, b: wbytes(c / "p.toml", proto(b)))
    case("stimuli build", "--out the protocol file", SB + ["--out", "p.toml"], setup=wp, names=("p.toml",),
         protect=("p.toml",))
    case("stimuli build", "--out a non-empty folder", SB + ["--out", "d"],
         setup=lambda c, b: (wp(c, b), wbytes(c / "d" / "notes.txt", "keep")), names=("d",), protect=("d",))
    case("stimuli build", "--out an existing set without --force", SB + ["--out", "st"],
         setup=lambda c, b: (wp(c, b), cp(b / "st", c / "st")), names=("st",), protect=("st",))
    case("stimuli build", "--force rebuild of an existing set", SB + ["--out", "st", "--force", "--seed", "2"],
         setup=lambda c, b: (wp(c, b), cp(b / "st", c / "st"), wbytes(c / "st" / "notes.txt", "keep")),
         expect="ok", protect=("st/notes.txt",), mutable=("st/*",), check=check_set_st)

    def tamper(c, b, names):
        wp(c, b)
        cp(b / "st", c / "st")
        wbytes(c / "victim.npy", "victim")
        wbytes(c / "victim.mp4", "victim")
        m = json.loads((c / "st" / "manifest.json").read_text())
        for s, n in zip(m["stimuli"], names):
            s["file"] = n.replace("{c}", str(c))
            if "video" in s:
                s["video"] = n.replace("{c}", str(c)).replace(".npy", ".mp4")
        wbytes(c / "st" / "manifest.json", json.dumps(m))
    case("stimuli build", "--force with a manifest naming ../victim.npy",
         SB + ["--out", "st", "--force"], setup=lambda c, b: tamper(c, b, ["../victim.npy"]), expect="any",
         protect=("victim.npy", "victim.mp4"), mutable=("st/*",))
    case("stimuli build", "--force with a manifest naming an absolute path",
         SB + ["--out", "st", "--force"], setup=lambda c, b: tamper(c, b, ["{c}/victim.npy"]), expect="any",
         protect=("victim.npy", "victim.mp4"), mutable=("st/*",))
    case("stimuli build", "--force with a manifest naming a link out of the folder",
         SB + ["--out", "st", "--force"],
         setup=lambda c, b: (tamper(c, b, ["lnk/victim.npy"]), os.symlink(str(c), c / "st" / "lnk")),
         expect="any", protect=("victim.npy", "victim.mp4"), mutable=("st/*",))
    case("stimuli build", "--force with manifest.json an array", SB + ["--out", "st", "--force"],
         setup=lambda c, b: (wp(c, b), cp(b / "st", c / "st"), wbytes(c / "st" / "manifest.json", "[1]")),
         expect="any", names=("manifest.json",), mutable=("st/*",))
    case("stimuli build", "--out a /dev/full node", SB + ["--out", "full"],
         setup=lambda c, b: (wp(c, b), mkdev(c / "full")), names=("full",), protect=("full",))
    case("stimuli build", "--out a file", SB + ["--out", "f"],
         setup=lambda c, b: (wp(c, b), wbytes(c / "f", "keep")), names=("f",), protect=("f",))
    case("stimuli build", "--out the dataset folder's dataset", SB + ["--out", "{b}/ds.npz"], setup=wp,
         names=("ds.npz",))
    for v in ("-1", "18446744073709551616", "nan"):
        case("stimuli build", "--seed %s" % v, SB + ["--out", "st", "--seed", v], setup=wp, names=("--seed",))


def check_set(r):
    return _check_set(r["c"] / "st")


def check_set_st(r):
    return _check_set(r["c"] / "st")


def _check_set(d):
    try:
        m = json.loads((d / "manifest.json").read_text())
    except (OSError, ValueError) as e:
        return "manifest unreadable: %s" % e
    for s in m.get("stimuli", []):
        if not (d / s["file"]).exists():
            return "manifest names a missing file " + s["file"]
    return None


# ---- render


def motion_npy(frames=240, joints=21, fill=None, base=None):
    if base is not None:
        return base
    vals = []
    for t in range(frames):
        for j in range(joints):
            vals += [0.1 * j, 0.05 * j + 0.01 * t, 0.0] if fill is None else [fill] * 3
    return npy_make("<f4", (frames, joints, 3), f32(vals))


def render_cases():
    def rc(name, setup_files, argv_extra=(), expect="error", names=(), timeout=90, mutable=("d/*.mp4", "d/*.png"),
           protect=()):
        def setup(c, b):
            (c / "d").mkdir()
            for n, data in setup_files(b).items():
                if data == "DIR":
                    (c / "d" / n).mkdir()
                elif data == "FIFO":
                    mkfifo(c / "d" / n)
                else:
                    wbytes(c / "d" / n, data)
        defaults = [x for k, v in (("--jobs", "1"), ("--preset", "ultrafast")) if k not in argv_extra for x in (k, v)]
        case("render", name, ["render", "d", *defaults, *argv_extra], setup=setup,
             expect=expect, names=names, timeout=timeout, mutable=mutable, protect=protect)
    good = lambda b: (b / "motion.npy").read_bytes()
    P = "--protocol"
    rc("valid one motion at 64x36", lambda b: {"a.npy": good(b), "protocol.toml": proto(b)}, expect="ok")
    rc("empty folder", lambda b: {}, names=("d",))
    rc("truncated .npy", lambda b: {"a.npy": good(b)[:1000], "protocol.toml": proto(b)}, names=("a.npy",))
    rc("header-only .npy", lambda b: {"a.npy": good(b)[:128], "protocol.toml": proto(b)}, names=("a.npy",))
    rc(".npy of 20 joints", lambda b: {"a.npy": motion_npy(joints=20), "protocol.toml": proto(b)},
       names=("a.npy", "20"))
    rc(".npy with a NaN", lambda b: {"a.npy": npy_edit_floats(good(b), lambda v, s: (v[:50] + [float("nan")] + v[51:], s)),
                                     "protocol.toml": proto(b)}, names=("a.npy",))
    rc(".npy with 1e30 values", lambda b: {"a.npy": npy_edit_floats(good(b), lambda v, s: ([1e30] * len(v), s)),
                                           "protocol.toml": proto(b)}, expect="any", names=("a.npy",))
    rc(".npy of 0 frames", lambda b: {"a.npy": motion_npy(frames=0), "protocol.toml": proto(b)}, names=("a.npy",))
    rc(".npy of 1 frame", lambda b: {"a.npy": motion_npy(frames=1), "protocol.toml": proto(b)}, expect="any",
       names=("a.npy",))
    rc(".npy float64", lambda b: {"a.npy": (lambda h, dd: npy_make("<f8", h["shape"], array.array(
        "d", array.array("f", dd)).tobytes()))(*npy_parse(good(b))), "protocol.toml": proto(b)}, expect="any",
       names=("a.npy", "float64", "<f8"))
    rc(".npy big-endian", lambda b: {"a.npy": (lambda h, dd: npy_make(">f4", h["shape"], dd))(*npy_parse(good(b))),
                                     "protocol.toml": proto(b)}, names=("a.npy",))
    rc(".npy fortran order", lambda b: {"a.npy": (lambda h, dd: npy_make("<f4", h["shape"], dd, True))(
        *npy_parse(good(b))), "protocol.toml": proto(b)}, expect="any", names=("a.npy", "fortran"))
    rc(".npy int32", lambda b: {"a.npy": npy_make("<i4", (240, 21, 3), b"\0" * (240 * 63 * 4)),
                                "protocol.toml": proto(b)}, names=("a.npy",))
    rc("a folder named x.npy", lambda b: {"x.npy": "DIR", "a.npy": good(b), "protocol.toml": proto(b)},
       expect="any", names=("x.npy",))
    rc("a fifo named x.npy", lambda b: {"x.npy": "FIFO", "protocol.toml": proto(b)}, names=("x.npy",), timeout=30)
    rc("output a.mp4 is a folder", lambda b: {"a.npy": good(b), "a.mp4": "DIR", "protocol.toml": proto(b)},
       names=("a.mp4",), protect=("d/a.mp4",))
    rc("output a.mp4 is a fifo", lambda b: {"a.npy": good(b), "a.mp4": "FIFO", "protocol.toml": proto(b)},
       names=("a.mp4",), timeout=30, protect=("d/a.mp4",))
    rc("protocol.toml in the folder broken", lambda b: {"a.npy": good(b), "protocol.toml": "[render\nwidth = 2"},
       names=("protocol.toml",))
    rc("protocol.toml odd width", lambda b: {"a.npy": good(b), "protocol.toml": proto(b).replace("width = 64",
                                                                                                  "width = 63")},
       names=("protocol.toml", "width"))
    for extra, nms in ((["--crf", "99"], ("--crf",)), (["--crf", "-1"], ("--crf",)), (["--crf", "nan"], ("--crf",)),
                       (["--preset", "warp"], ("--preset", "warp")),
                       (["--jobs", "18446744073709551616"], ("--jobs",)), (["--format", "gif"], ("--format",)),
                       (["--format", "png", "--frame", "-1"], ("--frame",)),
                       (["--format", "png", "--frame", "99999"], ("--frame", "99999")),
                       ([P, "none.toml"], ("none.toml",)), ([P, "/dev/null"], ("/dev/null",))):
        rc(" ".join(extra), lambda b: {"a.npy": good(b), "protocol.toml": proto(b)}, argv_extra=extra, names=nms)
    rc("--jobs 0 (auto?)", lambda b: {"a.npy": good(b), "protocol.toml": proto(b)}, argv_extra=["--jobs", "0"],
       expect="any", names=("--jobs",))
    rc("--jobs 1000 (more than stimuli)", lambda b: {"a.npy": good(b), "protocol.toml": proto(b)},
       argv_extra=["--jobs", "1000"], expect="any", names=("--jobs",))
    case("render", "folder missing", ["render", "none"], names=("none",))
    case("render", "folder is a file", ["render", "f"], setup=lambda c, b: wbytes(c / "f", "x"), names=("f",))
    case("render", "a stimulus set with a manifest naming a missing file", ["render", "st", "--jobs", "1"],
         setup=lambda c, b: (cp(b / "st", c / "st"), os.unlink(sorted((c / "st").glob("*.npy"))[0])),
         expect="any", names=(".npy",), mutable=("st/*.mp4",))


# ---- figure


def figure_cases():
    def fc(name, argv, files=None, expect="error", names=(), protect=(), timeout=None):
        def setup(c, b):
            for n, data in (files(b) if files else {"m.npy": (b / "motion.npy").read_bytes()}).items():
                if data == "FIFO":
                    mkfifo(c / n)
                elif data == "DEV":
                    mkdev(c / n)
                else:
                    wbytes(c / n, data)
        case("figure", name, ["figure", *argv], setup=setup, expect=expect, names=names, protect=protect,
             timeout=timeout)
    fc("valid stroboscopic svg", ["m.npy", "--style", "stroboscopic", "--out", "f.svg"], expect="ok")
    fc("valid rotoscopic png", ["m.npy", "--style", "rotoscopic", "--out", "f.png"], expect="ok")
    fc("motion missing", ["none.npy", "--out", "f.svg"], names=("none.npy",))
    fc("motion truncated", ["m.npy", "--out", "f.svg"], files=lambda b: {"m.npy": (b / "motion.npy").read_bytes()[:999]},
       names=("m.npy",))
    fc("motion with NaN", ["m.npy", "--out", "f.svg"],
       files=lambda b: {"m.npy": npy_edit_floats((b / "motion.npy").read_bytes(),
                                                 lambda v, s: ([float("nan")] + v[1:], s))}, names=("m.npy",))
    fc("motion 20 joints", ["m.npy", "--out", "f.svg"], files=lambda b: {"m.npy": motion_npy(joints=20)},
       names=("m.npy",))
    fc("motion 0 frames", ["m.npy", "--out", "f.svg"], files=lambda b: {"m.npy": motion_npy(frames=0)},
       names=("m.npy",))
    fc("motion 1 frame", ["m.npy", "--out", "f.svg"], files=lambda b: {"m.npy": motion_npy(frames=1)},
       expect="any", names=("m.npy",))
    fc("motion is a fifo", ["m.npy", "--out", "f.svg"], files=lambda b: {"m.npy": "FIFO"}, names=("m.npy",),
       timeout=30)
    fc("--out the motion", ["m.npy", "--out", "m.npy"], names=("m.npy", "--out"), protect=("m.npy",))
    fc("--out .jpg", ["m.npy", "--out", "f.jpg"], names=("f.jpg", ".jpg"))
    fc("--out no extension", ["m.npy", "--out", "f"], names=("--out", "f"))
    fc("--out a /dev/full node (.png)", ["m.npy", "--out", "full.png"],
       files=lambda b: {"m.npy": (b / "motion.npy").read_bytes(), "full.png": "DEV"}, names=("full.png",),
       protect=("full.png",))
    fc("--out a folder named f.svg", ["m.npy", "--out", "f.svg"],
       files=lambda b: {"m.npy": (b / "motion.npy").read_bytes(), "f.svg/x": "x"}, names=("f.svg",),
       protect=("f.svg",))
    for extra, nms in ((["--poses", "0"], ("--poses",)), (["--poses", "201"], ("--poses",)),
                       (["--times", "abc"], ("--times", "abc")), (["--times", "-1"], ("--times", "-1")),
                       (["--times", "nan"], ("--times", "nan")), (["--times", "1,,2"], ("--times",)),
                       (["--style", "rotoscopic", "--stride", "0"], ("--stride",)),
                       (["--scale", "nan"], ("--scale",)), (["--scale", "-1"], ("--scale",)),
                       (["--scale", "0"], ("--scale",)), (["--scale", "1e308"], ("--scale",)),
                       (["--scale", "1e6"], ("--scale",)), (["--style", "cubist"], ("--style",))):
        fc(" ".join(extra) if extra[-1] else extra[0] + " ''", ["m.npy", "--out", "f.png", *extra], names=nms,
           timeout=60)
    fc("--times '' (default times?)", ["m.npy", "--out", "f.svg", "--times", ""], expect="any", names=("--times",))
    fc("--times 1e308 (past the end, like 5 s)", ["m.npy", "--out", "f.svg", "--times", "1e308"],
       names=("--times", "1e308", "1e+308"))
    fc("--times 5 past a 4 s motion", ["m.npy", "--out", "f.svg", "--times", "5"], expect="any",
       names=("--times", "5"))


# ---- run (the study app)


def run_cases():
    R = ["run", "p.toml", "--stimuli", "st", "--data", "data", "--simulate", "1", "--fast", "--windowed",
         "--size", "160x90"]

    def base_setup(c, b, proto_text=None, copy_data=False):
        wbytes(c / "p.toml", proto_text if proto_text is not None else proto(b))
        cp(b / "st", c / "st")
        if copy_data:
            cp(b / "data", c / "data")

    def runc(name, extra=(), setup=None, expect="error", names=(), argv=None, timeout=60, protect=(), check=None,
             mutable=("data", "data/*"), hold_lock=None, line=False):
        case("run", name, argv if argv is not None else R + ["--participant", "07", *extra],
             setup=setup or base_setup, expect=expect, names=names, timeout=timeout, protect=protect, check=check,
             mutable=mutable, hold_lock=hold_lock, line=line)

    runc("valid simulated session", expect="ok", check=check_run_ok)
    for pid, nms in (("x" * 300, ("--participant",)), ("../x", ("--participant", "../x")), ("", ("--participant",)),
                     ("a b", ("--participant", "a b")), ("01/../../x", ("--participant",)),
                     ("sub-01", ("--participant", "sub-01")), ("ü", ("--participant",)), ("-1", ("--participant",))):
        runc("participant %r" % (pid if len(pid) < 20 else "300 chars"), argv=R + ["--participant", pid],
             names=nms, expect="any" if pid == "sub-01" else "error")
    runc("stimuli folder missing", setup=lambda c, b: wbytes(c / "p.toml", proto(b)), names=("st",))
    runc("stimuli folder empty", setup=lambda c, b: (wbytes(c / "p.toml", proto(b)), (c / "st").mkdir()),
         names=("st", "manifest.json"))
    runc("stimuli folder is a file", setup=lambda c, b: (wbytes(c / "p.toml", proto(b)), wbytes(c / "st", "x")),
         names=("st",))

    def st_mut(fn, proto_text=None):
        def s(c, b):
            base_setup(c, b, proto_text(b) if proto_text else None)
            fn(c / "st")
        return s

    def first_npy(st):
        m = json.loads((st / "manifest.json").read_text())
        return st / m["stimuli"][0]["file"]

    def manifest(fn):
        def f(st):
            m = json.loads((st / "manifest.json").read_text())
            r = fn(m)
            wbytes(st / "manifest.json", r if isinstance(r, str) else json.dumps(r))
        return f
    runc("a stimulus .npy missing", setup=st_mut(lambda st: os.unlink(first_npy(st))), names=(".npy",))
    runc("a stimulus .npy truncated", setup=st_mut(lambda st: wbytes(first_npy(st), first_npy(st).read_bytes()[:500])),
         names=(".npy",))
    runc("a stimulus .npy with NaN", setup=st_mut(lambda st: wbytes(first_npy(st), npy_edit_floats(
        first_npy(st).read_bytes(), lambda v, s: ([float("nan")] * 10 + v[10:], s)))), names=(".npy",))
    runc("a stimulus of 1 frame", setup=st_mut(lambda st: wbytes(first_npy(st), motion_npy(frames=1))),
         names=(".npy", "frames"))
    runc("a stimulus of 100 frames", setup=st_mut(lambda st: wbytes(first_npy(st), motion_npy(frames=100))),
         names=(".npy", "100"))
    runc("a stimulus .npy a folder", setup=st_mut(lambda st: (os.unlink(first_npy(st)), first_npy(st).mkdir())),
         names=(".npy",))
    runc("manifest.json missing", setup=st_mut(lambda st: os.unlink(st / "manifest.json")), names=("manifest.json", "st"))
    runc("manifest.json an array", setup=st_mut(manifest(lambda m: "[]")), names=("manifest.json",))
    runc("manifest.json not JSON", setup=st_mut(manifest(lambda m: "{stimuli")), names=("manifest.json",))
    runc("manifest version 2", setup=st_mut(manifest(lambda m: set_in(m, ["version"], 2))),
         names=("manifest.json", "version"))
    runc("manifest fps 30", setup=st_mut(manifest(lambda m: _set_fps(m, 30))), names=("manifest.json", "fps"))
    runc("manifest names a file outside the set", setup=st_mut(manifest(
        lambda m: set_in(m, ["stimuli", 0, "file"], "../../etc/passwd"))), names=("manifest.json", "../"))
    runc("manifest with a duplicated id", setup=st_mut(manifest(
        lambda m: set_in(m, ["stimuli", 1, "id"], m["stimuli"][0]["id"]))), names=("manifest.json", "id"))
    runc("manifest with an unknown category", setup=st_mut(manifest(
        lambda m: set_in(m, ["stimuli", 0, "category"], "Foo"))), names=("manifest.json", "Foo", "category"))
    runc("set of 2 per category, protocol asks 15", setup=st_mut(lambda st: None, lambda b: proto(b).replace(
        "count = 2", "count = 15")), names=("15", "2"))
    runc("present = video, a video missing",
         setup=st_mut(lambda st: os.unlink(first_npy(st).with_suffix(".mp4")),
                      lambda b: proto(b).replace("[session]", '[session]\npresent = "video"')), names=(".mp4",))
    runc("present = video, a video truncated",
         setup=st_mut(lambda st: wbytes(first_npy(st).with_suffix(".mp4"),
                                        first_npy(st).with_suffix(".mp4").read_bytes()[:300]),
                      lambda b: proto(b).replace("[session]", '[session]\npresent = "video"')), names=(".mp4",))
    runc("present = video (valid)", setup=st_mut(lambda st: None, lambda b: proto(b).replace(
        "[session]", '[session]\npresent = "video"')), expect="ok", check=check_run_ok)

    def sess(key_val, expect="error", names=None, line=True, name=None, timeout=60):
        k = key_val.split("=")[0].strip()
        runc("session: " + (name or key_val), setup=lambda c, b: base_setup(c, b, re.sub(
            r"(?m)^%s = .*\n" % re.escape(k), "", proto(b)).replace("[session]", "[session]\n" + key_val)),
             expect=expect, names=names or ("p.toml", k.split(".")[-1]), line=line, timeout=timeout)
    for kv in ("repetitions = 0", "repetitions = -1", "repetitions = 1e308", "repetitions = nan",
               "repetitions = 18446744073709551616", "plays_per_trial = 0", "break_every = -1",
               "inter_trial_interval_ms = nan", "inter_trial_interval_ms = -5", "fixation_ms = 1e308",
               'present = "hologram"', "confirm_response = 2", "seed = -1", "seed = nan", "instructions = 5",
               "repetitons = 1", "practice_trials = -1", "practice_trials = 1000000"):
        sess(kv)
    sess("inter_trial_interval_ms = 1e308", name="inter_trial_interval_ms = 1e308 (would wait forever)")
    sess("repetitions = 1\nrepetitions = 2", name="duplicated key repetitions", names=("p.toml", "repetitions"))
    for kv in ("[session.scale]\npoints = 1", "[session.scale]\npoints = 0", "[session.scale]\npoints = 1000",
               "[session.scale]\npoints = nan", "[session.scale]\nlow_label = 5"):
        runc("session: " + kv.replace("\n", " "), setup=lambda c, b, kv=kv: base_setup(c, b, proto(b) + "\n" + kv + "\n"),
             names=("p.toml", kv.split("\n")[1].split()[0]), line=True)
    runc("session: an 800-character instruction page",
         setup=lambda c, b: base_setup(c, b, proto(b).replace("[session]", '[session]\ninstructions = ["%s"]' % (
             "word " * 160))), expect="ok", check=check_run_ok)
    runc("session: 100 instruction pages",
         setup=lambda c, b: base_setup(c, b, proto(b).replace("[session]", '[session]\ninstructions = [%s]' % (
             ", ".join('"page %d"' % i for i in range(100))))), expect="ok", check=check_run_ok)
    runc("protocol CR-only line endings", setup=lambda c, b: base_setup(c, b, proto(b).replace("\n", "\r")),
         expect="any", names=("p.toml",), line=True)
    runc("protocol missing", argv=["run", "none.toml", "--stimuli", "st", "--participant", "07", "--simulate", "1"],
         names=("none.toml",))
    runc("protocol is a folder", argv=["run", "d.toml", "--stimuli", "st", "--participant", "07", "--simulate", "1"],
         setup=lambda c, b: (c / "d.toml").mkdir(), names=("d.toml",))
    runc("protocol of another stimulus set (frames 120)",
         setup=lambda c, b: base_setup(c, b, proto(b).replace("frames = 240", "frames = 120")),
         names=("frames", "120", "240"))
    for extra, nms in ((["--size", "0x0"], ("--size",)), (["--size", "100000x100000"], ("--size",)),
                       (["--size", "abcx"], ("--size", "abcx")), (["--display", "99"], ("--display", "99")),
                       (["--stop-after", "-1"], ("--stop-after",)), (["--simulate", "-1"], ("--simulate",)),
                       (["--simulate", "nan"], ("--simulate",))):
        argv = list(R)
        for i in range(len(argv) - 1):
            if argv[i] == extra[0]:
                argv[i + 1] = extra[1]
                break
        else:
            argv += extra
        runc(" ".join(extra), argv=argv + ["--participant", "07"], names=nms)
    case("run", "--stop-after 0 (exit 3: ended early)", R + ["--participant", "07", "--stop-after", "0"],
         setup=base_setup, expect="any", names=("--stop-after",), ok_rc=(0, 3), mutable=("data", "data/*"))
    runc("--data is a file", setup=lambda c, b: (base_setup(c, b), wbytes(c / "data", "x")), names=("data",),
         protect=("data",), mutable=())
    runc("--data a /dev/full node", setup=lambda c, b: (base_setup(c, b), mkdev(c / "data")), names=("data",),
         protect=("data",), mutable=())
    runc("--screenshots is a file", ["--screenshots", "shots"], setup=lambda c, b: (base_setup(c, b),
                                                                                  wbytes(c / "shots", "x")),
         names=("shots", "--screenshots"), protect=("shots",))
    runc("--fast without --simulate", argv=["run", "p.toml", "--stimuli", "st", "--data", "data", "--participant",
                                             "07", "--fast", "--windowed", "--size", "160x90"],
         names=("--fast", "--simulate"))
    runc("no --simulate under the offscreen driver (nobody can answer)",
         argv=["run", "p.toml", "--stimuli", "st", "--data", "data", "--participant", "07", "--windowed", "--size",
               "160x90"], names=("offscreen", "SDL_VIDEODRIVER", "display", "window"), timeout=25)
    # sessions of participant 01 (one complete session in the base data)
    RP = R + ["--participant", "01"]
    runc("finished participant re-run without --new-session", argv=RP,
         setup=lambda c, b: base_setup(c, b, copy_data=True), names=("01", "--new-session"), protect=("data",))
    runc("finished participant with --new-session", argv=RP + ["--new-session"],
         setup=lambda c, b: base_setup(c, b, copy_data=True), expect="ok", protect=_session1_files(),
         check=lambda r: None if (r["c"] / "data/sub-01/beh/sub-01_task-naturalness_run-2_session.json").exists()
         else "no run-2 session file")
    runc("--resume with nothing to resume", argv=RP + ["--resume"], setup=lambda c, b: base_setup(c, b, copy_data=True),
         expect="any", names=("--resume", "01"), protect=("data",))
    runc("--resume and --new-session together", argv=RP + ["--resume", "--new-session"],
         setup=lambda c, b: base_setup(c, b, copy_data=True), names=("--resume", "--new-session"), protect=("data",))
    runc("participant's folder locked by another process", argv=RP + ["--new-session"],
         setup=lambda c, b: base_setup(c, b, copy_data=True), names=("lock", "01", "pid", "another", "held"),
         protect=("data",), hold_lock="data/sub-01/beh/.natlab-lock", timeout=40)

    def stopped(c, b, proto_after=None):
        base_setup(c, b)
        r = subprocess.run([NATLAB] + [a.replace("{c}", str(c)) for a in R + ["--participant", "09", "--stop-after",
                                                                             "2"]],
                           cwd=c, env=ENV, capture_output=True, timeout=60)
        if proto_after:
            wbytes(c / "p.toml", proto_after(b))
    RS = R + ["--participant", "09"]
    runc("resume with an edited protocol", argv=RS + ["--resume"],
         setup=lambda c, b: stopped(c, b, lambda b: proto(b).replace("plays_per_trial = 1", "plays_per_trial = 2")),
         names=("p.toml", "plays_per_trial", "protocol"), mutable=("data", "data/*"))
    runc("resume (valid)", argv=RS + ["--resume"], setup=lambda c, b: stopped(c, b), expect="ok",
         check=check_resume_ok)
    runc("unfinished session, re-run without flags (simulated: must refuse, not ask)", argv=RS,
         setup=lambda c, b: stopped(c, b), names=("--resume", "--new-session"))
    runc("unfinished session with a torn last row, resume", argv=RS + ["--resume"],
         setup=lambda c, b: (stopped(c, b), _tear_last_row(c / "data/sub-09/beh/sub-09_task-naturalness_beh.tsv")),
         expect="ok", check=check_resume_ok)
    runc("ratings TSV replaced by a folder, resume", argv=RS + ["--resume"],
         setup=lambda c, b: (stopped(c, b), os.unlink(c / "data/sub-09/beh/sub-09_task-naturalness_beh.tsv"),
                             (c / "data/sub-09/beh/sub-09_task-naturalness_beh.tsv").mkdir()),
         names=("sub-09_task-naturalness_beh.tsv",))
    runc("session JSON an array, resume", argv=RS + ["--resume"],
         setup=lambda c, b: (stopped(c, b), wbytes(c / "data/sub-09/beh/sub-09_task-naturalness_run-1_session.json",
                                                    "[1]")),
         names=("sub-09_task-naturalness_run-1_session.json",))


def _set_fps(m, v):
    if "fps" in m:
        m["fps"] = v
    else:
        m.setdefault("header", {})["fps"] = v
    return m


def _session1_files():
    return ("data/sub-01/beh/sub-01_task-naturalness_run-1_session.json",
            "data/sub-01/beh/sub-01_task-naturalness_run-1_events.tsv")


def _tear_last_row(p):
    b = p.read_bytes()
    wbytes(p, b[: len(b) - 8])


def _tsv_rows(p):
    lines = Path(p).read_text().splitlines()
    return [l.split("\t") for l in lines[1:] if l.strip()], lines[0].split("\t")


def check_run_ok(r):
    d = r["c"] / "data"
    tsvs = list(d.glob("sub-*/beh/*_beh.tsv"))
    if not tsvs:
        return "no ratings TSV written"
    rows, head = _tsv_rows(tsvs[0])
    if len(rows) != 6:
        return "ratings TSV has %d rows, expected 6" % len(rows)
    js = list(d.glob("sub-*/beh/*_session.json"))
    if js:
        try:
            s = json.loads(js[0].read_text())
            st = s.get("status")
            if st not in (None, "complete"):
                return "session status %r after a complete run" % st
        except ValueError:
            return "session JSON unreadable"
    return None


def check_resume_ok(r):
    p = r["c"] / "data/sub-09/beh/sub-09_task-naturalness_beh.tsv"
    if not p.exists():
        return "no ratings TSV"
    rows, head = _tsv_rows(p)
    try:
        si, ri = head.index("stimulus"), head.index("repetition")
    except ValueError:
        return "TSV without stimulus/repetition columns"
    full = [x for x in rows if len(x) == len(head) and x[head.index("rating")] not in ("", "n/a")]
    keys = [(x[si], x[ri]) for x in full]
    if len(set(keys)) != len(keys):
        return "duplicated (stimulus, repetition) rows after resume"
    if len(set(keys)) != 6:
        return "%d distinct trials rated after resume, expected 6" % len(set(keys))
    return None


# ---- analyze


def tsv(rows, head=("participant", "session", "trial", "block", "stimulus", "category", "repetition", "rating",
                    "response_time_ms"), sep="\t", eol="\n"):
    return eol.join([sep.join(head)] + [sep.join(str(x) for x in r) for r in rows]) + eol


def strong_rows():
    lines = STRONG.read_text().splitlines()
    return [l.split("\t") for l in lines[1:]]


def with_rating(row_i, val):
    def f():
        rows = strong_rows()
        rows[row_i][7] = val
        return tsv(rows)
    return f


def analyze_cases():
    A = ["analyze"]

    def ac(name, files, extra=(), expect="error", names=("r.tsv",), line=False, timeout=None, check=None,
           inputs=("r.tsv",), vague_if=None):
        def setup(c, b):
            for n, t in files().items():
                if t == "DIR":
                    (c / n).mkdir(parents=True)
                elif t == "FIFO":
                    mkfifo(c / n)
                else:
                    wbytes(c / n, t)
        case("analyze", name, A + list(inputs) + ["--out", "rep", *extra], setup=setup, expect=expect, names=names,
             line=line, timeout=timeout, check=check, vague_if=vague_if)
    ac("valid strong.tsv", lambda: {"r.tsv": STRONG.read_text()}, expect="ok", check=check_report)
    for v in ("0", "-1", "6", "99", "3.5", "abc", "1e308", "nan", "inf", "", "5.0", "+3", "0x3"):
        ac("rating %r" % v, lambda v=v: {"r.tsv": with_rating(10, v)()},
           names=("r.tsv:", "rating"), line=True,
           expect="any" if v in ("5.0", "+3", "") else "error")
    ac("rating 6 with --exclude-out-of-scale", lambda: {"r.tsv": with_rating(10, "6")()}, ["--exclude-out-of-scale"],
       expect="ok", check=lambda r: None if "exclu" in Path(r["c"] / "rep/report.md").read_text().lower() else
       "the report does not mention the excluded rating")
    ac("rating n/a (no response)", lambda: {"r.tsv": with_rating(10, "n/a")()}, expect="ok", check=check_report)
    ac("the same file twice", lambda: {"r.tsv": STRONG.read_text()}, inputs=("r.tsv", "r.tsv"), names=("r.tsv",))
    ac("two files with the same contents", lambda: {"r.tsv": STRONG.read_text(), "r2.tsv": STRONG.read_text()},
       inputs=("r.tsv", "r2.tsv"), names=("r.tsv", "r2.tsv"))
    ac("a file and its folder", lambda: {"d/r.tsv": STRONG.read_text()}, inputs=("d", "d/r.tsv"), names=("r.tsv",))
    ac("a duplicated column", lambda: {"r.tsv": tsv([r + [r[7]] for r in strong_rows()],
                                                    head=tuple(STRONG.read_text().splitlines()[0].split("\t")) + (
                                                        "rating",))},
       names=("r.tsv", "rating"))
    ac("a duplicated trial row", lambda: {"r.tsv": tsv(strong_rows() + [strong_rows()[3]])},
       names=("r.tsv", strong_rows()[3][4]), line=False)
    ac("zero variance, equal means", lambda: {"r.tsv": tsv([r[:7] + ["3"] + r[8:] for r in strong_rows()])},
       expect="any", names=("variance", "degenerate", "r.tsv", "do not vary"))
    ac("zero variance within groups, different means",
       lambda: {"r.tsv": tsv([r[:7] + [{"Gen": "1", "Orig": "5", "Bln": "3"}[r[5]]] + r[8:] for r in strong_rows()])},
       expect="any", names=("variance", "degenerate", "r.tsv", "do not vary"))
    ac("one level only", lambda: {"r.tsv": tsv([r for r in strong_rows() if r[5] == "Gen"])},
       names=("level", "category", "Gen"))
    ac("two levels", lambda: {"r.tsv": tsv([r for r in strong_rows() if r[5] != "Gen"])}, expect="ok",
       check=check_report)
    ac("one rating per level", lambda: {"r.tsv": tsv([r for r in strong_rows() if r[4] in ("Gen_01", "Orig_01",
                                                                                          "Bln_01")][:3])},
       expect="any", names=("r.tsv", "level", "rating"))

    def levels(n, per=2):
        rows = []
        for i in range(n):
            for p in range(per):
                rows.append(["sub-%02d" % p, 1, i, 1, "s%04d" % i, "L%04d" % i, 1, 1 + (i + p) % 5, 500])
        return tsv(rows)
    ac("100 levels", lambda: {"r.tsv": levels(100)}, expect="any", names=("level",), timeout=60)
    ac("1,000 levels", lambda: {"r.tsv": levels(1000)}, expect="any", names=("level", "1000"), timeout=60)
    ac("empty file", lambda: {"r.tsv": ""}, names=("r.tsv",))
    ac("header only", lambda: {"r.tsv": tsv([])}, names=("r.tsv",))
    ac("missing rating column", lambda: {"r.tsv": tsv([r[:7] + r[8:] for r in strong_rows()],
                                                      head=("participant", "session", "trial", "block", "stimulus",
                                                            "category", "repetition", "response_time_ms"))},
       names=("r.tsv", "rating"))
    ac("comma-separated with a .tsv name", lambda: {"r.tsv": tsv(strong_rows(), sep=",")}, names=("r.tsv",))
    ac(".csv (valid)", lambda: {"r.csv": tsv(strong_rows(), sep=",")}, inputs=("r.csv",), expect="ok")
    ac("binary file", lambda: {"r.tsv": bytes(range(256)) * 8}, names=("r.tsv",))
    ac("UTF-16 file", lambda: {"r.tsv": STRONG.read_text().encode("utf-16")}, names=("r.tsv",))
    ac("UTF-8 BOM", lambda: {"r.tsv": "\ufeff" + STRONG.read_text()}, expect="any", names=("r.tsv",))
    ac("CR-only line endings", lambda: {"r.tsv": STRONG.read_text().replace("\n", "\r")}, expect="any",
       names=("r.tsv",), line=True)
    ac("CRLF line endings", lambda: {"r.tsv": STRONG.read_text().replace("\n", "\r\n")}, expect="ok",
       check=check_report)
    ac("a folder without TSVs", lambda: {"d/x.txt": "x"}, inputs=("d",), names=("d",))
    ac("a fifo", lambda: {"r.tsv": "FIFO"}, names=("r.tsv",), timeout=20)
    ac("missing file", lambda: {}, names=("r.tsv",))
    ac("a row with an extra field", lambda: {"r.tsv": tsv(strong_rows()[:10] + [strong_rows()[10] + ["x"]] +
                                                          strong_rows()[11:])},
       expect="any", names=("r.tsv:",), line=True,
       vague_if=lambda r: "10 of 9 fields" if re.search(r"10 of 9 fields \(an incomplete row", r["out"]) else None)
    ac("a torn row in the middle", lambda: {"r.tsv": tsv(strong_rows()[:10] + [strong_rows()[10][:4]] +
                                                         strong_rows()[11:])},
       expect="any", names=("r.tsv:",), line=True,
       check=lambda r: None if r["rc"] != 0 or "12" in r["out"] else "the torn line (12) is not named")
    ac("empty participant", lambda: {"r.tsv": tsv([[""] + r[1:] if i == 3 else r for i, r in enumerate(strong_rows())])},
       names=("r.tsv:", "participant"), line=True)
    ac("empty category", lambda: {"r.tsv": tsv([r[:5] + [""] + r[6:] if i == 3 else r
                                               for i, r in enumerate(strong_rows())])},
       names=("r.tsv:", "category"), line=True)
    ac("a 1 MB field", lambda: {"r.tsv": tsv([r[:4] + ["x" * (1 << 20)] + r[5:] if i == 3 else r
                                             for i, r in enumerate(strong_rows())])}, expect="any")
    ac("quoted fields", lambda: {"r.tsv": tsv([['"%s"' % x for x in r] for r in strong_rows()])}, expect="any",
       names=("r.tsv",))
    S = lambda: {"r.tsv": STRONG.read_text()}
    for extra, nms in ((["--by", "nosuch"], ("nosuch", "--by")), (["--levels", "Gen", "Foo"], ("Foo", "--levels")),
                       (["--levels", "Gen", "Gen", "Orig", "Bln"], ("Gen", "--levels")),
                       (["--conf-level", "nan"], ("--conf-level",)), (["--conf-level", "0.3"], ("--conf-level",)),
                       (["--conf-level", "1"], ("--conf-level",)), (["--scale", "5", "1"], ("--scale",)),
                       (["--scale", "1", "1"], ("--scale",)), (["--scale", "1", "1000000"], ("--scale", "rating")),
                       (["--scale", "nan", "5"], ("--scale",)), (["--unit", "trial"], ("--unit",)),
                       (["--stimuli", "none"], ("none", "--stimuli"))):
        ac(" ".join(extra), S, extra, names=nms, expect="any" if extra[:3] == ["--scale", "1", "1000000"] else "error")
    ac("--levels a subset (Gen Orig)", S, ["--levels", "Gen", "Orig"], expect="any", names=("--levels", "Bln"))
    ac("--unit participant with one participant", lambda: {"r.tsv": tsv([r for r in strong_rows() if r[0] == "sub-01"])},
       ["--unit", "participant"], expect="any", names=("participant",))
    ac("--unit stimulus", S, ["--unit", "stimulus"], expect="ok", check=check_report)
    case("analyze", "--stimuli a set whose manifest is an array",
         A + ["r.tsv", "--out", "rep", "--stimuli", "st"],
         setup=lambda c, b: (wbytes(c / "r.tsv", STRONG.read_text()), cp(b / "st", c / "st"),
                             wbytes(c / "st" / "manifest.json", "[1]")), names=("manifest.json",))
    case("analyze", "--stimuli a set that does not match the ratings",
         A + ["r.tsv", "--out", "rep", "--stimuli", "{b}/st"],
         setup=lambda c, b: wbytes(c / "r.tsv", STRONG.read_text()), expect="any", names=("st", "stimul"))
    case("analyze", "--out names the input file", A + ["r.tsv", "--out", "r.tsv"],
         setup=lambda c, b: wbytes(c / "r.tsv", STRONG.read_text()), names=("r.tsv", "--out"), protect=("r.tsv",))
    case("analyze", "--out the data folder itself", A + ["d", "--out", "d"],
         setup=lambda c, b: wbytes(c / "d" / "r.tsv", STRONG.read_text()), expect="any", names=("d", "--out"),
         protect=("d/r.tsv",), mutable=("d",))
    case("analyze", "--out a /dev/full node", A + ["r.tsv", "--out", "full"],
         setup=lambda c, b: (wbytes(c / "r.tsv", STRONG.read_text()), mkdev(c / "full")), names=("full",),
         protect=("full",))
    case("analyze", "--out under /dev/full", A + ["r.tsv", "--out", "/dev/full/rep"],
         setup=lambda c, b: wbytes(c / "r.tsv", STRONG.read_text()), names=("/dev/full",))
    case("analyze", "--out a folder of other files", A + ["r.tsv", "--out", "rep"],
         setup=lambda c, b: (wbytes(c / "r.tsv", STRONG.read_text()), wbytes(c / "rep" / "notes.md", "keep")),
         expect="any", protect=("rep/notes.md",))
    case("analyze", "the study's data folder (valid)", A + ["{b}/data", "--out", "rep"], expect="ok",
         check=check_report)
    case("analyze", "a data folder with a torn events line", A + ["data", "--out", "rep"],
         setup=lambda c, b: (cp(b / "data", c / "data"), [_tear_last_row(p) for p in (c / "data").rglob("*_events.tsv")]),
         expect="ok", check=check_report)
    case("analyze", "weak.tsv and strong.tsv together (different participants?)",
         A + [str(WEAK), str(STRONG), "--out", "rep"], expect="any", names=("weak.tsv", "strong.tsv"))


def check_report(r):
    p = r["c"] / "rep" / "results.json"
    if not p.exists():
        return "no results.json"
    return None


# ---- stats


def stats_cases():
    def num_check(lo, hi):
        def f(r):
            try:
                v = float(r["stdout"].split()[0])
            except (ValueError, IndexError):
                return "stdout is not a number: %r" % r["stdout"][:80]
            return None if lo <= v <= hi else "value %g outside [%g, %g]" % (v, lo, hi)
        return f

    def sc(name, args, expect="error", names=(), check=None, scan=True, timeout=None):
        case("stats", name, ["stats", *args], expect=expect, names=names, check=check, scan_stdout=scan,
             timeout=timeout)
    sc("ptukey 3.5 3 1e15", ["ptukey", "3.5", "3", "1e15"], "ok", check=num_check(0.9644, 0.9645))
    sc("ptukey 3.5 3 1e308", ["ptukey", "3.5", "3", "1e308"], "ok", check=num_check(0.9644, 0.9645))
    sc("ptukey 3.5 3 inf", ["ptukey", "3.5", "3", "inf"], "ok", check=num_check(0.9644, 0.9645))
    sc("ptukey 1e5 3 27 (lower tail = 1)", ["ptukey", "1e5", "3", "27"], "ok", check=num_check(0.999999, 1.0))
    sc("ptukey 3e4 3 27 (lower tail = 1)", ["ptukey", "3e4", "3", "27"], "ok", check=num_check(0.999999, 1.0))
    sc("ptukey inf 3 27", ["ptukey", "inf", "3", "27"], "any", check=lambda r: num_check(1, 1)(r) if r["rc"] == 0
       else None, names=("inf", "Q", "q"))
    sc("ptukey 0 3 27", ["ptukey", "0", "3", "27"], "ok", check=num_check(0, 0))
    sc("ptukey 1e308 3 27 --upper", ["ptukey", "1e308", "3", "27", "--upper"], "ok",
       check=lambda r: None if r["stdout"].strip().startswith("<") else num_check(0, 1e-300)(r))
    sc("ptukey 3.5 1000 27", ["ptukey", "3.5", "1000", "27"], "ok", check=num_check(0, 1e-3), timeout=60)
    sc("ptukey 3.5 2 1", ["ptukey", "3.5", "2", "1"], "ok", check=num_check(0.5, 1))
    for args, nms in ((["-1", "3", "27"], ("-1", "Q", "q")), (["nan", "3", "27"], ("nan", "Q", "q")),
                      (["abc", "3", "27"], ("abc",)), (["3.5", "1", "27"], ("K", "k", "1")),
                      (["3.5", "1.5", "27"], ("1.5", "K", "k")), (["3.5", "1e308", "27"], ("1e308", "K", "k")),
                      (["3.5", "18446744073709551616", "27"], ("K", "k", "18446744073709551616")),
                      (["3.5", "3", "0"], ("DF", "df", "0")), (["3.5", "3", "0.5"], ("DF", "df", "0.5")),
                      (["3.5", "3", "-1"], ("DF", "df", "-1")), (["3.5", "3", "nan"], ("DF", "df", "nan")),
                      (["3.5", "3", "-inf"], ("DF", "df")), (["3.5", "3", ""], ("DF", "df")),
                      (["3.5", "3"], ("DF", "df")), (["3.5,", "3", "27"], ("3.5,", "Q", "q"))):
        sc("ptukey " + " ".join(a if a else "''" for a in args), ["ptukey", *args], names=nms)
    sc("qtukey 0.95 3 27", ["qtukey", "0.95", "3", "27"], "ok", check=num_check(3.50, 3.52))
    sc("qtukey 0 3 27", ["qtukey", "0", "3", "27"], "ok", check=num_check(0, 0))
    sc("qtukey 1 3 27 (inf is the answer)", ["qtukey", "1", "3", "27"], "any", scan=False, names=("P", "p", "1"))
    sc("qtukey 0.95 3 1e308", ["qtukey", "0.95", "3", "1e308"], "ok", check=num_check(3.31, 3.32))
    sc("qtukey 1e-300 3 27 --upper", ["qtukey", "1e-300", "3", "27", "--upper"], "any", names=("P", "p"),
       timeout=20)
    sc("qtukey 0.95 1000 27", ["qtukey", "0.95", "1000", "27"], "any", names=("K", "k"), timeout=60)
    for args, nms in ((["1.5", "3", "27"], ("1.5", "P", "p")), (["-0.1", "3", "27"], ("-0.1", "P", "p")),
                      (["nan", "3", "27"], ("nan", "P", "p")), (["0.95", "1", "27"], ("K", "k")),
                      (["0.95", "3", "0"], ("DF", "df")), (["0.95", "3", "nan"], ("DF", "df"))):
        sc("qtukey " + " ".join(args), ["qtukey", *args], names=nms)
    sc("stats frobnicate", ["frobnicate"], names=("frobnicate",))


# --------------------------------------------------------------------------------------------
# the workspace


def build_base(b, log):
    """The valid inputs every case derives from."""
    def run(args, **kw):
        r = subprocess.run([NATLAB] + args, cwd=b, env=ENV, capture_output=True, text=True, timeout=300, **kw)
        if r.returncode != 0:
            raise SystemExit("setup failed: natlab %s\n%s%s" % (" ".join(args), r.stdout[-2000:], r.stderr[-2000:]))
        return r
    t0 = time.time()
    cp(BANDAI, b / "bvh")
    run(["dataset", "build", "bvh", "--out", "ds.npz", "--split-by", "clip", "--test-fraction", "0.5"])
    run(["dataset", "build", "bvh", "--out", "ds0.npz"])                       # 0 test clips (take split)
    run(["dataset", "build", "bvh", "--out", "dsall.npz", "--split-by", "clip", "--test-fraction", "0.99"])
    run(["dataset", "build", "bvh", "--out", "ds120.npz", "--split-by", "clip", "--test-fraction", "0.5",
         "--window", "120", "--hop", "60"])
    run(["dataset", "build", str(CC_DIR / "002_03.bvh"), "--joint-map", str(CC_DIR / "cc-rig.toml"),
         "--out", "dscc.npz"])
    run(["train", "--dataset", "ds.npz", "--out", "m.pt", "--epochs", "1", "--channels", "4", "4", "4",
         "--final-channels", "4", "--latent", "8", "--threads", "1"])
    wbytes(b / "p.toml", """version = 1
name = "tiny"
[stimuli]
dataset = "ds.npz"
model = "m.pt"
frames = 240
fps = 60
seed = 1
[stimuli.gen]
count = 2
[stimuli.orig]
count = 2
[stimuli.bln]
count = 2
[render]
width = 64
height = 36
preset = "ultrafast"
[session]
repetitions = 1
plays_per_trial = 1
practice_trials = 0
break_every = 0
inter_trial_interval_ms = 0
fixation_ms = 0
""")
    run(["stimuli", "build", "p.toml", "--out", "st"])
    run(["render", "st", "--jobs", "2"])
    m = json.loads((b / "st" / "manifest.json").read_text())
    cp(b / "st" / m["stimuli"][0]["file"], b / "motion.npy")
    run(["run", "p.toml", "--stimuli", "st", "--participant", "01", "--data", "data", "--simulate", "1", "--fast",
         "--windowed", "--size", "160x90"])
    cp(STRONG, b / "r.tsv")
    log("workspace ready in %.0f s (%s)" % (time.time() - t0, b))


# --------------------------------------------------------------------------------------------
# running and classifying

def fmt_argv(argv, c, b):
    return [a.replace("{c}", str(c)).replace("{b}", str(b)) for a in argv]


def shell_line(argv):
    import shlex
    return "natlab " + " ".join(shlex.quote(a) for a in argv)


def why_line(out, why):
    return next((l.strip() for l in out.splitlines() if why.split(":")[0] in l), why)


def clip_text(t, line_max=2000, total_max=200000):
    """Outputs as the classifier sees them: lines cut to 2,000 characters, 200 kB in all (a command that
    echoes a 2 MB token must not make the regexes below quadratic)."""
    lines = t[: total_max * 4].splitlines(keepends=True)
    out = "".join(l if len(l) <= line_max else l[:line_max] + "[…]\n" for l in lines)
    return out[:total_max]


def message_of(out):
    """The line that says what went wrong: the first with "error", else the first line."""
    lines = [l for l in out.splitlines() if l.strip()]
    for l in lines:
        if "error" in l.lower():
            return l.strip()
    return lines[0].strip() if lines else ""


def protected_paths(cs, argv, c, b):
    """(path, globs that may change) for every input the command names (existing files/folders, not after
    --out/-o/--data/--screenshots; the case's `mutable` globs apply) and every path of the case's explicit
    `protect` list (strict: every file there before must stay as it was; new files are allowed)."""
    out = []
    skip = False
    seen = set()
    explicit = {str(c / p) for p in cs["protect"]}
    for a in argv:
        if skip:
            skip = False
            continue
        if a in ("--out", "-o", "--data", "--screenshots"):
            skip = True
            continue
        if a.startswith("-") or not a:
            continue
        p = Path(a) if os.path.isabs(a) else c / a
        if not os.path.lexists(p) or str(p) in ("/dev/null", "/dev/zero", "/dev/full") or str(p) in explicit:
            continue
        rel = os.path.relpath(p, c)
        if any(fnmatch.fnmatch(rel, g) for g in cs["mutable"]) or str(p) in seen:
            continue
        seen.add(str(p))
        out.append((p, cs["mutable"]))
    for p in sorted(explicit):
        out.append((Path(p), ()))
    return out


def compare(before, after, mutable_rel, root_rel):
    """How a protected path changed: a file changed, replaced or deleted; for a folder, a file that was
    there changed or went (new files are outputs). None when it held."""
    if before is None:
        return None
    if after is None:
        return "deleted"
    if before[0] != after[0]:
        return "replaced (%s -> %s)" % (before[0], after[0])
    if before[0] == "d":
        a = dict(after[1])
        for rel, v in before[1]:
            full = os.path.normpath(os.path.join(root_rel, rel))
            if os.path.basename(rel) == ".natlab-lock" or any(fnmatch.fnmatch(full, g) for g in mutable_rel):
                continue
            if rel not in a:
                return "lost %s" % rel
            if a[rel] != v:
                return "changed %s" % rel
        return None
    if before != after:
        return "changed"
    return None


def name_in(name, text):
    pat = re.escape(name)
    if re.match(r"\w", name):
        pat = r"(?<![A-Za-z0-9_])" + pat
    if re.search(r"\w$", name):
        pat += r"(?![A-Za-z0-9_])"
    return re.search(pat, text, re.I) is not None


def run_case(i, cs, ws, b, timeout_default):
    c = ws / "cases" / ("%03d" % i)
    c.mkdir(parents=True)
    res = dict(i=i, group=cs["group"], name=cs["name"], expect=cs["expect"], c=c, rc=None, out="", stdout="",
               verdict=None, why="", cmd="")
    try:
        if cs["setup"]:
            cs["setup"](c, b)
    except Exception as e:  # a broken case is reported, not hidden
        res.update(verdict="setup-failed", why="setup: %r" % e)
        return res
    argv = fmt_argv(cs["argv"], c, b)
    res["cmd"] = shell_line([a if not a.startswith(str(c) + "/") else a[len(str(c)) + 1:] for a in argv]).replace(
        str(b), "$BASE")
    prot = protected_paths(cs, argv, c, b)
    before = {str(p): path_state(p) for p, _ in prot}
    snap0 = snapshot(c)
    lockf = None
    if cs["hold_lock"]:
        import fcntl
        lp = c / cs["hold_lock"]
        lp.parent.mkdir(parents=True, exist_ok=True)
        lockf = open(lp, "a+")
        fcntl.flock(lockf, fcntl.LOCK_EX | fcntl.LOCK_NB)
    t = cs["timeout"] or timeout_default
    t0 = time.time()
    p = subprocess.Popen([NATLAB] + argv, cwd=c, env=ENV, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, start_new_session=True)
    timed_out = False
    try:
        so, se = p.communicate(timeout=t)
    except subprocess.TimeoutExpired:
        timed_out = True
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        so, se = p.communicate()
    finally:
        if lockf:
            lockf.close()
    res["secs"] = time.time() - t0
    so = clip_text(so.decode("utf-8", "replace"))
    se = clip_text(se.decode("utf-8", "replace"))
    res.update(rc=p.returncode, stdout=so, out=se + so)
    msg = (message_of(se) or message_of(so)) if p.returncode != 0 else \
        ([l for l in (se + so).splitlines() if l.strip()] or [""])[-1]
    res["msg"] = msg[:400].replace(str(b), "$BASE")

    # --- bad outcomes
    bad = []
    if timed_out:
        bad.append("hang: no exit after %d s" % t)
    elif p.returncode < 0 or p.returncode >= 128:
        bad.append("killed by a signal (rc %d)" % p.returncode)
    if "unexpected error" in res["out"].lower():
        bad.append('"unexpected error"')
    for ps, mut in prot:
        why = compare(before[str(ps)], path_state(ps), mut, os.path.relpath(ps, c))
        if why:
            bad.append("input %s %s" % (os.path.relpath(ps, c), why))
    if cs["nan_scan"] and not timed_out:
        snap1 = snapshot(c)
        for rel, v in sorted(snap1.items()):
            if v[0] == "f" and snap0.get(rel) != v:
                why = file_nonfinite(c / rel)
                if why:
                    bad.append("%s: %s" % (rel, why))
                    break
        if cs["scan_stdout"] and p.returncode == 0:
            m = NONFINITE_TOKEN.search(so)
            if m:
                bad.append("stdout holds %r" % m.group(0))
    if cs["check"] and not timed_out and not bad:
        try:
            why = cs["check"](res)
        except Exception as e:
            why = "check raised %r" % e
        if why:
            bad.append(why)
    if not timed_out and p.returncode in cs["ok_rc"] and cs["expect"] == "error":
        bad.append("exit 0 where an error was expected")
    if not timed_out and p.returncode not in cs["ok_rc"] and 0 < p.returncode < 128 and cs["expect"] == "ok":
        bad.append("a valid input failed (rc %d)" % p.returncode)
    if bad:
        res.update(verdict="bad", why="; ".join(bad))
        return res
    if p.returncode in cs["ok_rc"]:
        why = cs["vague_if"](res) if cs["vague_if"] else None
        res.update(verdict="vague" if why else "ok", why=why or "")
        if why:
            res["msg"] = why_line(res["out"], why)
        return res
    # --- error: clear or vague
    text = se + so
    named = [n for n in cs["names"] if n and name_in(n, text)]
    if not named:
        res.update(verdict="vague", why="names none of: " + ", ".join(repr(n) for n in cs["names"]))
        return res
    m0 = re.search(r"\.\w{1,5}:0:", text)
    if m0:
        res.update(verdict="vague", why="gives line 0 (%s)" % m0.group(0))
        return res
    if cs["line"] and all(FILE_LIKE.search(n) or n.endswith(":") for n in named):
        if not re.search(r":([1-9]\d*)\b", text):
            res.update(verdict="vague", why="no line number >= 1 for a text input")
            return res
    res.update(verdict="clear", why="")
    return res


def table_rows(results):
    groups = {}
    for r in results:
        groups.setdefault(r["group"], []).append(r)
    order = sorted(groups, key=lambda g: [x["i"] for x in groups[g]][0])
    rows = []
    for g in order + ["all"]:
        rs = results if g == "all" else groups[g]
        n = len(rs)
        ok = sum(1 for r in rs if r["verdict"] == "ok")
        clear = sum(1 for r in rs if r["verdict"] == "clear") + ok
        vague = sum(1 for r in rs if r["verdict"] == "vague")
        bad = sum(1 for r in rs if r["verdict"] == "bad")
        broken = sum(1 for r in rs if r["verdict"] == "setup-failed")
        rows.append((g, n, clear, ok, vague, bad, broken))
    return rows


def render_report(results, meta):
    rows = table_rows(results)
    out = []
    out.append("# natlab robustness sweep\n")
    out.append("%s — %s cases in %.0f s, natlab %s (commit %s)\n" % (
        meta["date"], len(results), meta["secs"], meta["version"], meta["commit"]))
    out.append("| command | tried | clear | (of which ok) | vague | bad |" + (" setup failed |" if any(r[6] for r in rows) else ""))
    out.append("|---|---:|---:|---:|---:|---:|" + ("---:|" if any(r[6] for r in rows) else ""))
    for g, n, clear, ok, vague, bad, broken in rows:
        name = "**all**" if g == "all" else "`%s`" % g
        line = "| %s | %d | %d | %d | %d | %d |" % (name, n, clear, ok, vague, bad)
        if any(r[6] for r in rows):
            line += " %d |" % broken
        out.append(line)
    out.append("\n`$BASE` is the sweep's valid workspace (dataset ds.npz, model m.pt, protocol p.toml, set st/); "
               "each case runs in its own folder.")
    out.append("\n*clear* counts errors that name the file/line or option/key/value, plus valid edge inputs "
               "that succeeded with finite outputs (*ok*).\n\n")
    for kind in ("bad", "vague", "setup-failed"):
        sel = [r for r in results if r["verdict"] == kind]
        if not sel:
            continue
        out.append("## %s (%d)\n" % (kind, len(sel)))
        for r in sel:
            out.append("- **%s: %s** — %s  " % (r["group"], r["name"], r["why"]))
            out.append("  `%s` → rc %s: %s" % (r["cmd"].replace("`", "'"), r["rc"],
                                               ("`" + r["msg"].replace("`", "'") + "`") if r.get("msg") else "(no message)"))
        out.append("")
    return "\n".join(out) + "\n"


def render_terminal(results, meta):
    rows = table_rows(results)
    lines = ["", "%-16s %6s %6s %6s %6s %6s" % ("command", "tried", "clear", "(ok)", "vague", "bad")]
    for g, n, clear, ok, vague, bad, broken in rows:
        lines.append("%-16s %6d %6d %6d %6d %6d%s" % (g, n, clear, ok, vague, bad,
                                                      ("  setup failed: %d" % broken) if broken else ""))
    for kind in ("bad", "vague", "setup-failed"):
        sel = [r for r in results if r["verdict"] == kind]
        if sel:
            lines.append("\n%s (%d):" % (kind.upper(), len(sel)))
            for r in sel:
                lines.append("  [%s] %s — %s" % (r["group"], r["name"], r["why"]))
                lines.append("      %s  -> rc %s: %s" % (r["cmd"][:300], r["rc"], r.get("msg", "")[:300]))
    return "\n".join(lines)


def main():
    global NATLAB
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--natlab", default=NATLAB, help="the natlab binary (default: build/natlab)")
    ap.add_argument("--out", default=str(REPO / "out" / "robustness-sweep.md"), help="Markdown report")
    ap.add_argument("--only", help="run only cases whose 'command: name' matches this regex (case-insensitive)")
    ap.add_argument("--jobs", type=int, default=2, help="cases at once (at most 2 on the shared machine)")
    ap.add_argument("--timeout", type=int, default=45, help="seconds per case unless the case says otherwise")
    ap.add_argument("--keep", action="store_true", help="keep the temp workspace")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    ap.add_argument("--json", help="also write every case's result as JSON here")
    a = ap.parse_args()
    NATLAB = str(Path(a.natlab).resolve())
    define_cases()
    sel = [(i, c) for i, c in enumerate(CASES, 1)
           if not a.only or re.search(a.only, "%s: %s" % (c["group"], c["name"]), re.I)]
    if a.list:
        for i, c in sel:
            print("%3d  %-14s %s" % (i, c["group"], c["name"]))
        print("%d cases" % len(sel))
        return 0
    if not os.access(NATLAB, os.X_OK):
        raise SystemExit("no natlab binary at %s (build it first)" % NATLAB)
    ws = Path(tempfile.mkdtemp(prefix="natlab-sweep-"))
    b = ws / "base"
    b.mkdir()
    t0 = time.time()
    log = lambda s: print(s, file=sys.stderr, flush=True)
    try:
        build_base(b, log)
        base_before = snapshot(b)
        results = []
        done = [0]
        lock = threading.Lock()

        def one(ic):
            r = run_case(ic[0], ic[1], ws, b, a.timeout)
            with lock:
                done[0] += 1
                if r["verdict"] in ("bad", "vague", "setup-failed"):
                    log("[%3d/%d] %-5s %s: %s — %s" % (done[0], len(sel), r["verdict"], r["group"], r["name"],
                                                      r["why"]))
                elif done[0] % 25 == 0:
                    log("[%3d/%d] ..." % (done[0], len(sel)))
            return r
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, min(a.jobs, 2))) as ex:
            results = list(ex.map(one, sel))
        base_after = snapshot(b)
        changed = [k for k in base_before if base_before[k] != base_after.get(k)]
        if changed:
            results.append(dict(i=len(CASES) + 1, group="(workspace)", name="base inputs changed by some case",
                                verdict="bad", why="changed: " + ", ".join(changed[:10]), cmd="", rc=None, msg=""))
        try:
            version = subprocess.run([NATLAB, "--version"], capture_output=True, text=True).stdout.strip()
        except OSError:
            version = "?"
        try:
            commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True,
                                    text=True).stdout.strip()
        except OSError:
            commit = "?"
        meta = dict(date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), secs=time.time() - t0,
                    version=version, commit=commit)
        print(render_terminal(results, meta))
        md = render_report(results, meta)
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(md)
        if a.json:
            Path(a.json).write_text(json.dumps([{k: (str(v) if isinstance(v, Path) else v) for k, v in r.items()
                                                 if k not in ("stdout",)} for r in results], indent=1))
        print("\nwrote %s (%.0f s)%s" % (a.out, time.time() - t0, ("; workspace kept in %s" % ws) if a.keep else ""))
        return 1 if any(r["verdict"] in ("bad", "setup-failed") for r in results) else 0
    finally:
        if not a.keep:
            shutil.rmtree(ws, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
