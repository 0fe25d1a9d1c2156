#!/usr/bin/env python3
"""test_msgfields.py: every field of every LCM type reaches its consumers (msgs/rb_msgfields.h).

  test_msgfields.py log2csv --lcm-gen LCM_GEN --log2csv EXE --log2csv-mf EXE --log2csv-omit EXE
  test_msgfields.py gen --lcm-gen LCM_GEN --cc CC --include DIR...
  test_msgfields.py monitor --lcm-gen LCM_GEN --monitor EXE --monitor-omit EXE

log2csv (ctest test_msgfields_log2csv): for each type of msgs/rtbush/<type>.lcm, and of the
scratch types of tests/data/msgfields (every construct the table knows: each primitive, fixed,
variable and mixed 2-D and 3-D arrays, string and byte arrays, nested structs and arrays of
them), a message with a distinct value in every scalar is made and encoded by lcm-gen's own
Python (lcm-gen -p, so not through the table under test), written into an LCM log, and
converted by rtbush-log2csv; each CSV must have exactly the columns this script derives from
the .lcm file by its own reading (checked against lcm-gen's Python __slots__), in order, and
every value: integers exactly, doubles and floats bitwise (%.17g, %.9g), strings with their
quotes and commas. bushing_loads_t with another n on the same channel is skipped as
mismatched. Negative control: rtbush-log2csv-omit (the same program on a table made without
sim_status_t.server_version) must fail this check, naming that column.

monitor (ctest test_msgfields_monitor): the same messages of the four types rtbush-monitor
reads, in an LCM log it reads through LCM's file:// provider (no network): --once --json has
under each message's "fields" every field of the .lcm with its value (arrays as nested lists);
"rejected", "window" and "total" hold every rejected_*, window_* and total_* field; the text
snapshot lists every rejected_* counter. Negative control: rtbush-monitor-omit (the table
without sim_status_t.server_version) must fail it.

gen (ctest test_msgfields_gen): msgs/gen_fields.py fails, exit 1 with a message naming the
file and what is wrong, on each construct it does not take (an unknown member type, an enum,
a struct that holds itself, more than 8 dimensions, a file not named after its struct, a type
with strings without a checked decoder, lcm-gen's dump in a form it does not know, lcm-gen's
own errors), and writes nothing then; and a table with a field left out (--omit) does not
compile: its layout check names the gap.
"""
import argparse
import csv
import glob
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
GEN = os.path.join(SRC, "msgs", "gen_fields.py")
PRIMS = {"int8_t", "int16_t", "int32_t", "int64_t", "float", "double", "boolean", "byte",
         "string"}
FAILS = []


def fail(msg):
    FAILS.append(msg)
    print("FAIL: " + msg)


# ---- this test's own reading of .lcm files (not gen_fields.py's, not lcm-gen -d) ----------

def read_lcm(path):
    """(package, struct, [(type, name, [dim...])]): dims are ints or length-field names."""
    text = open(path, encoding="utf-8").read()
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    pkg = re.search(r"\bpackage\s+([\w.]+)\s*;", text)
    m = re.search(r"\bstruct\s+(\w+)\s*\{(.*)\}", text, re.S)
    fields = []
    for stmt in m.group(2).split(";"):
        stmt = stmt.strip()
        if not stmt or stmt.startswith("const "):
            continue
        t, rest = stmt.split(None, 1)
        for decl in rest.split(","):
            name = re.match(r"\s*(\w+)", decl).group(1)
            dims = [int(d) if d.isdigit() else d for d in re.findall(r"\[\s*(\w+)\s*\]", decl)]
            fields.append((t.split(".")[-1], name, dims))
    return pkg.group(1) if pkg else "", m.group(1), fields


def lcm_python(lcm_gen, files, out):
    subprocess.run([lcm_gen, "-p", "--ppath", out] + files, check=True)
    sys.path.insert(0, out)


class Filler:
    """Distinct values, one per scalar, in the form lcm-gen's Python encodes."""

    def __init__(self, types, seed):
        self.types, self.c = types, seed

    def scalar(self, t, name):
        self.c += 1
        c = self.c
        if t == "int8_t":
            return (c % 120) - 60
        if t == "int16_t":
            return -1000 - c
        if t == "int32_t":
            return 100000 + c
        if t == "int64_t":
            return (1 << 62) + c  # beyond 2^53: must not go through a double
        if t == "float":
            return struct.unpack(">f", struct.pack(">f", c + 0.1))[0]
        if t == "double":
            return (c + 0.1) * 1.0000000000000002 ** c
        if t == "boolean":
            return c % 2 == 1
        if t == "byte":
            return c % 256
        if t == "string":
            return '%s "%d", x' % (name, c)  # a quote and a comma: the CSV quoting
        raise AssertionError(t)

    def value(self, t, name, dims, lengths):
        if not dims:
            if t in PRIMS:
                return self.scalar(t, name)
            return self.message(t)
        d = dims[0]
        n = d if isinstance(d, int) else lengths[d]
        items = [self.value(t, name, dims[1:], lengths) for _ in range(n)]
        if t == "byte" and len(dims) == 1:
            return bytes(items)
        return items

    def message(self, tname, lengths=None):
        mod = __import__(self.types[tname]["pkg"], fromlist=[tname])
        msg = getattr(mod, tname)()
        fields = self.types[tname]["fields"]
        lengths = dict(lengths or {})
        length_names = {d for _, _, dims in fields for d in dims if isinstance(d, str)}
        for k, (t, name, dims) in enumerate(fields):
            if name in length_names:
                v = lengths.setdefault(name, 2 + k % 2)  # 2 or 3 elements
            else:
                v = self.value(t, name, dims, lengths)
            setattr(msg, name, v)
        return msg


def columns(types, tname, msg, prefix=""):
    """[(column, type, value)] of msg in rtbush-log2csv's order and names."""
    out = []
    for t, name, dims in types[tname]["fields"]:
        def walk(v, col, rest):
            if not rest:
                if t in PRIMS:
                    out.append((col, t, v))
                else:
                    out.extend(columns(types, t, v, col + "."))
                return
            for i, e in enumerate(v):
                walk(e, "%s_%d" % (col, i), rest[1:])
        walk(getattr(msg, name), prefix + name, dims)
    return out


def write_log(path, events):
    with open(path, "wb") as f:
        for k, (channel, data) in enumerate(events):
            ch = channel.encode()
            f.write(struct.pack(">IqqII", 0xEDA1DA01, k, 1000000 + k, len(ch), len(data)))
            f.write(ch + data)


def check_csv(path, tname, want_rows, label):
    """want_rows: [(log_utime, [(column, type, value)])]; one message per failure."""
    if not os.path.exists(path):
        return ["%s: %s: no CSV %s" % (label, tname, os.path.basename(path))]
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    errs = []
    want_header = ["log_utime"] + [c for c, _, _ in want_rows[0][1]]
    header = rows[0]
    missing = [c for c in want_header if c not in header]
    extra = [c for c in header if c not in want_header]
    if missing:
        errs.append("%s: %s: columns missing: %s" % (label, tname, ", ".join(missing)))
    if extra:
        errs.append("%s: %s: columns not in the .lcm: %s" % (label, tname, ", ".join(extra)))
    if not missing and not extra and header != want_header:
        errs.append("%s: %s: columns out of order: %s" % (label, tname, ",".join(header)))
    if len(rows) - 1 != len(want_rows):
        errs.append("%s: %s: %d rows, want %d" % (label, tname, len(rows) - 1, len(want_rows)))
    for (utime, cols), row in zip(want_rows, rows[1:]):
        got = dict(zip(header, row))
        if got.get("log_utime") != str(utime):
            errs.append("%s: %s: log_utime %s, want %d" % (label, tname, got.get("log_utime"), utime))
        for col, t, v in cols:
            if col not in got:
                continue
            g = got[col]
            if t == "string":
                ok = g == v
            elif t == "float":  # %.9g: reads back to the same float, not the same double
                ok = struct.unpack(">f", struct.pack(">f", float(g)))[0] == v
            elif t == "double":
                ok = float(g) == v
            elif t == "boolean":
                ok = g == str(int(v))
            else:
                ok = g == str(v)
            if not ok:
                errs.append("%s: %s.%s = %r, want %r" % (label, tname, col, g, v))
    return errs


def run_log2csv(exe, log, outdir):
    p = subprocess.run([exe, log, outdir], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True)
    return p.returncode, p.stdout + p.stderr


def every_field(types, exe, tmp, label, extra_events=()):
    """Log one message per type (and extra_events), convert, check: [(failure)], stdout."""
    events, want = [], {}
    f = Filler(types, 0)
    for k, tname in enumerate(sorted(types)):
        msg = f.message(tname)
        events.append(("MF." + tname, msg.encode()))
        want[tname] = [(1000000 + len(events) - 1, columns(types, tname, msg))]
    for channel, msg, tname, row in extra_events:
        events.append((channel, msg.encode()))
        if row:
            want[tname].append((1000000 + len(events) - 1, columns(types, tname, msg)))
    log = os.path.join(tmp, label + ".lcmlog")
    write_log(log, events)
    out = os.path.join(tmp, label + ".csv")
    rc, text = run_log2csv(exe, log, out)
    errs = [] if rc == 0 else ["%s: rtbush-log2csv exit %d: %s" % (label, rc, text)]
    for tname in sorted(types):
        errs += check_csv(os.path.join(out, "MF.%s.csv" % tname), tname, want[tname], label)
    return errs, text


def load_types(files):
    types = {}
    for p in files:
        pkg, name, fields = read_lcm(p)
        if name != os.path.splitext(os.path.basename(p))[0]:
            fail("%s: this test read struct %s" % (p, name))
        types[name] = {"pkg": pkg, "fields": fields}
    # this reading against lcm-gen's: the same fields in the same order
    for name, t in types.items():
        mod = __import__(t["pkg"], fromlist=[name])
        slots = list(getattr(mod, name).__slots__)
        mine = [n for _, n, _ in t["fields"]]
        if slots != mine:
            fail("%s: this test reads fields %s, lcm-gen %s" % (name, mine, slots))
    return types


def test_log2csv(a):
    tmp = tempfile.mkdtemp(prefix="rtbush_test_msgfields.")
    try:
        rt_files = sorted(glob.glob(os.path.join(SRC, "msgs", "rtbush", "*.lcm")))
        mf_files = sorted(glob.glob(os.path.join(SRC, "tests", "data", "msgfields", "*.lcm")))
        lcm_python(a.lcm_gen, rt_files + mf_files, os.path.join(tmp, "py"))
        rt = load_types(rt_files)
        mf = load_types(mf_files)
        nfields = sum(len(t["fields"]) for t in rt.values())
        print("msgs/rtbush: %d types, %d fields; tests/data/msgfields: %d types, %d fields" %
              (len(rt), nfields, len(mf), sum(len(t["fields"]) for t in mf.values())))
        if len(rt) < 8 or "server_version" not in [n for _, n, _ in rt["sim_status_t"]["fields"]]:
            fail("msgs/rtbush: not the types this test knows (%s)" % sorted(rt))

        # 1. every field of every rtbush type, with its value; another n is mismatched
        f = Filler(rt, 5000)
        extra = [("MF.bushing_loads_t", f.message("bushing_loads_t", {"n": 5}), None, False),
                 ("MF.bushing_loads_t", f.message("bushing_loads_t", {"n": 2}),
                  "bushing_loads_t", True)]
        errs, text = every_field(rt, a.log2csv, tmp, "rtbush", extra)
        for e in errs:
            fail(e)
        want = "%d events, %d channels; skipped: 0 undecodable, 0 unknown type, 1 mismatched" % (
            len(rt) + 2, len(rt))
        if want not in text:
            fail("rtbush-log2csv's summary: %r, want %r" % (text.strip().splitlines()[-1], want))
        if not errs:
            print("ok: every field of the %d rtbush types, %d CSV columns, has its value" %
                  (len(rt), sum(len(open(p).readline().split(",")) - 1 for p in
                                glob.glob(os.path.join(tmp, "rtbush.csv", "*.csv")))))

        # 2. the scratch types: every construct
        errs, _ = every_field(mf, a.log2csv_mf, tmp, "mf")
        for e in errs:
            fail(e)
        if not errs:
            print("ok: every construct of tests/data/msgfields: mf_all_t's %d columns" %
                  open(os.path.join(tmp, "mf.csv", "MF.mf_all_t.csv")).readline().count(","))

        # 3. negative control: a table without sim_status_t.server_version fails the check
        errs, _ = every_field(rt, a.log2csv_omit, tmp, "omit")
        named = [e for e in errs if "sim_status_t: columns missing: server_version" in e]
        if not named or len(errs) != 1:
            fail("negative control: a table without sim_status_t.server_version gave %r" % errs)
        else:
            print("ok: negative control: without sim_status_t.server_version -> %s" % named[0])
    finally:
        shutil.rmtree(tmp)


# ---- monitor ---------------------------------------------------------------------------------

def json_of(types, tname, msg):
    """What rtbush-monitor's "fields" should be for msg: every field, arrays as lists."""
    out = {}
    for t, name, dims in types[tname]["fields"]:
        def conv(v, rest):
            if rest:
                return [conv(e, rest[1:]) for e in v]
            if t == "boolean":
                return int(v)
            if t in PRIMS:
                return v
            return json_of(types, t, v)
        out[name] = conv(getattr(msg, name), dims)
    return out


def monitor_check(types, exe, tmp, label):
    import json
    f = Filler(types, 7000)
    sections = [("VEHICLE_STATE", "vehicle_state_t", "vehicle_state"),
                ("BUSHING_LOADS", "bushing_loads_t", "bushing_loads"),
                ("TIMING", "timing_t", "timing"), ("SIM_STATUS", "sim_status_t", "sim_status")]
    msgs = {tname: f.message(tname) for _, tname, _ in sections}
    log = os.path.join(tmp, label + ".lcmlog")
    write_log(log, [("MF." + ch, msgs[tname].encode()) for ch, tname, _ in sections])
    url = "file://%s?speed=0" % log
    errs = []
    p = subprocess.run([exe, "--lcm-url", url, "--prefix", "MF.", "--once", "--json", "--span", "0",
                        "--timeout", "5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, timeout=30)
    try:
        d = json.loads(p.stdout)
    except ValueError as e:
        return ["%s: rtbush-monitor --json exit %d, not JSON (%s): %s %s" %
                (label, p.returncode, e, p.stdout[-500:], p.stderr)]
    for _, tname, key in sections:
        want = json_of(types, tname, msgs[tname])
        got = (d.get(key) or {}).get("fields")
        if not isinstance(got, dict):
            errs.append("%s: %s: no \"fields\" (%r)" % (label, key, d.get(key)))
            continue
        missing = [k for k in want if k not in got]
        if missing:
            errs.append("%s: %s: fields missing: %s" % (label, tname, ", ".join(missing)))
        if list(got) != [k for k in want if k in got]:
            errs.append("%s: %s: fields not those of the .lcm, in order: %s" %
                        (label, tname, list(got)))
        for k in want:
            if k in got and got[k] != want[k]:
                errs.append("%s: %s.%s = %r, want %r" % (label, tname, k, got[k], want[k]))
    # the groups of fields by prefix: every one of them, with its value
    for key, tname, prefix, group in (("sim_status", "sim_status_t", "rejected_", "rejected"),
                                      ("timing", "timing_t", "window_", "window"),
                                      ("timing", "timing_t", "total_", "total")):
        want = {n[len(prefix):]: getattr(msgs[tname], n)
                for _, n, _ in types[tname]["fields"] if n.startswith(prefix)}
        got = (d.get(key) or {}).get(group)
        if got != want:
            errs.append("%s: %s.%s = %r, want %r" % (label, key, group, got, want))
    p = subprocess.run([exe, "--lcm-url", url, "--prefix", "MF.", "--once", "--span", "0",
                        "--timeout", "5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, timeout=30)
    for _, n, _ in types["sim_status_t"]["fields"]:
        if n.startswith("rejected_"):
            item = "%s %d" % (n[len("rejected_"):], getattr(msgs["sim_status_t"], n))
            if not re.search(r"(^|  )%s(  |$)" % re.escape(item), p.stdout, re.M):
                errs.append("%s: the text snapshot (exit %d) has no %r: %s%s" %
                            (label, p.returncode, item, p.stdout, p.stderr))
    return errs


def test_monitor(a):
    tmp = tempfile.mkdtemp(prefix="rtbush_test_msgfields_monitor.")
    try:
        rt_files = sorted(glob.glob(os.path.join(SRC, "msgs", "rtbush", "*.lcm")))
        lcm_python(a.lcm_gen, rt_files, os.path.join(tmp, "py"))
        rt = load_types(rt_files)
        errs = monitor_check(rt, a.monitor, tmp, "monitor")
        for e in errs:
            fail(e)
        if not errs:
            print("ok: rtbush-monitor --json has every field of sim_status_t, timing_t, "
                  "vehicle_state_t and bushing_loads_t with its value, and every rejected_*, "
                  "window_* and total_* in its groups")
        errs = monitor_check(rt, a.monitor_omit, tmp, "omit")
        if errs != ["omit: sim_status_t: fields missing: server_version"]:
            fail("negative control: a table without sim_status_t.server_version gave %r" % errs)
        else:
            print("ok: negative control: without sim_status_t.server_version -> %s" % errs[0])
    finally:
        shutil.rmtree(tmp)


# ---- gen -------------------------------------------------------------------------------------

def gen(a, tmp, files, msgcheck=None, extra=()):
    c, h = os.path.join(tmp, "t.c"), os.path.join(tmp, "rb_msgfields_types.h")
    for p in (c, h):
        if os.path.exists(p):
            os.remove(p)
    mc = msgcheck or os.path.join(SRC, "msgs", "rb_msgcheck.h")
    p = subprocess.run([sys.executable, GEN, "--lcm-gen", a.lcm_gen, "--msgcheck", mc,
                        "--out-c", c, "--out-h", h] + list(extra) + files,
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True)
    return p.returncode, p.stderr, os.path.exists(c) or os.path.exists(h)


def lcm_file(tmp, name, body):
    p = os.path.join(tmp, name + ".lcm")
    with open(p, "w") as f:
        f.write("package rtbush;\n\n" + body + "\n")
    return p


def test_gen(a):
    tmp = tempfile.mkdtemp(prefix="rtbush_test_msgfields_gen.")
    try:
        rt_files = sorted(glob.glob(os.path.join(SRC, "msgs", "rtbush", "*.lcm")))
        rc, err, wrote = gen(a, tmp, rt_files)
        if rc != 0 or not wrote:
            fail("gen_fields.py on msgs/rtbush: exit %d: %s" % (rc, err))
        fake = os.path.join(tmp, "fake-lcm-gen")
        with open(fake, "w") as f:  # another lcm-gen: a dump line of a form it does not know
            f.write("#!/bin/sh\nprintf 'struct rtbush.bad_t [hash=0x12]\\n\\tint64_t utime\\n"
                    "\\tdouble x <3>\\n'\n")
        os.chmod(fake, 0o755)
        empty_check = os.path.join(tmp, "empty_check.h")
        open(empty_check, "w").write("/* no checked decoders */\n")
        cases = [
            ("an unknown member type", "bad_t", "struct bad_t { int64_t utime; widget_t w; }",
             {}, r"bad_t\.lcm:3: rtbush\.bad_t\.w: type rtbush\.widget_t is neither an LCM primitive "
                 r"nor a struct of the files given"),
            ("an enum", "bad_t", "enum bad_e { A, B }\nstruct bad_t { int64_t utime; }", {},
             r"bad_t\.lcm:3: enum rtbush\.bad_e: enums are not supported"),
            ("a struct that holds itself", "bad_t", "struct bad_t { int32_t a; bad_t x; }", {},
             r"rtbush\.bad_t contains itself \(rtbush\.bad_t -> rtbush\.bad_t\)"),
            ("9 dimensions", "bad_t",
             "struct bad_t { int32_t n; double x[n][1][1][1][1][1][1][1][1]; }", {},
             r"bad_t\.lcm:3: rtbush\.bad_t\.x: 9 dimensions, at most 8"),
            ("a file not named after its struct", "bad_t", "struct other_t { int64_t utime; }",
             {}, r"bad_t\.lcm: expected struct bad_t"),
            ("strings without a checked decoder", "bad_t",
             "struct bad_t { int64_t utime; string s; }", {"msgcheck": empty_check},
             r"rtbush\.bad_t has strings or variable-length arrays, so it must be decoded "
             r"through rtbush_bad_t_decode_checked, which empty_check\.h does not declare"),
            ("a syntax error (lcm-gen's)", "bad_t", "struct bad_t { int64_t utime }", {},
             r"bad_t\.lcm: lcm-gen refuses it: .*bad_t\.lcm : 3"),
            ("a length that is not an integer (lcm-gen's)", "bad_t",
             "struct bad_t { double n; double x[n]; }", {},
             r"lcm-gen refuses it: Array dimension 'n' must be an integer type"),
            ("a dump line it does not know", "bad_t", "struct bad_t { int64_t utime; }",
             {"lcm_gen": fake}, r"line 3 of `lcm-gen -d bad_t\.lcm` is not understood: "
                                r"'\\tdouble x <3>'"),
        ]
        for what, name, body, kw, want in cases:
            p = lcm_file(tmp, name, body)
            b = argparse.Namespace(lcm_gen=kw.get("lcm_gen", a.lcm_gen))
            rc, err, wrote = gen(b, tmp, [p], kw.get("msgcheck"))
            if rc != 1 or not re.search(want, err) or wrote:
                fail("gen_fields.py on %s: exit %d, wrote %s, stderr %r; want 1, nothing, /%s/" %
                     (what, rc, wrote, err, want))
            else:
                print("ok: %s: %s" % (what, err.strip()))
            os.remove(p)

        # a table with a field left out does not compile: the layout check names the gap
        for omit, want in (("driver_input_t.gear", "between brake and flags is not in the table"),
                           ("sim_status_t.server_version",
                            "after dropped_queue_full is not in the table")):
            rc, err, wrote = gen(a, tmp, rt_files, extra=["--omit", omit])
            if rc != 0:
                fail("gen_fields.py --omit %s: exit %d: %s" % (omit, rc, err))
                continue
            inc = sum((["-I", d] for d in a.include), [])
            p = subprocess.run([a.cc, "-std=gnu11", "-fsyntax-only", "-I", tmp] + inc +
                               [os.path.join(tmp, "t.c")], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, universal_newlines=True)
            if p.returncode == 0 or want not in p.stdout:
                fail("--omit %s: the table compiled (exit %d) or without /%s/: %s" %
                     (omit, p.returncode, want, p.stdout[-2000:]))
            else:
                print("ok: --omit %s does not compile: %s" % (omit, want))
        # and the whole table does (the same compiler, the same includes)
        gen(a, tmp, rt_files)
        inc = sum((["-I", d] for d in a.include), [])
        p = subprocess.run([a.cc, "-std=gnu11", "-fsyntax-only", "-Wall", "-Werror", "-I", tmp] +
                           inc + [os.path.join(tmp, "t.c")], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, universal_newlines=True)
        if p.returncode != 0:
            fail("the full table does not compile here: %s" % p.stdout[-2000:])
    finally:
        shutil.rmtree(tmp)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["log2csv", "gen", "monitor"])
    ap.add_argument("--lcm-gen", default="lcm-gen")
    ap.add_argument("--log2csv")
    ap.add_argument("--log2csv-mf")
    ap.add_argument("--log2csv-omit")
    ap.add_argument("--monitor")
    ap.add_argument("--monitor-omit")
    ap.add_argument("--cc", default="cc")
    ap.add_argument("--include", action="append", default=[])
    a = ap.parse_args()
    if a.mode == "log2csv":
        test_log2csv(a)
    elif a.mode == "monitor":
        test_monitor(a)
    else:
        test_gen(a)
    if FAILS:
        print("test_msgfields.py %s: %d failure(s)" % (a.mode, len(FAILS)))
        return 1
    print("test_msgfields.py %s: ok" % a.mode)
    return 0


if __name__ == "__main__":
    sys.exit(main())
