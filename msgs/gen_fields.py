#!/usr/bin/env python3
"""gen_fields.py: the field table of the LCM types (msgs/rb_msgfields.h), generated at build time.

    gen_fields.py --lcm-gen LCM_GEN --msgcheck rb_msgcheck.h --out-c TABLE.c --out-h TYPES.h
                  [--omit TYPE.FIELD] [--no-layout-check] FILE.lcm...

The types are read with lcm-gen's own parser (`lcm-gen -d FILE.lcm` prints every struct it
parsed, one member a line), so the table lists exactly the fields lcm-gen generates C for. For
each struct TABLE.c holds an rb_mf_type: its name, sizeof, fingerprint getter, decode, cleanup,
encode and encoded-size wrappers, and an rb_mf_field per member (name, kind, offsetof in the
lcm-gen struct, element size, dimensions: a constant or the index of the length field, the
nested type). Beside each field a _Static_assert checks its C type in the lcm-gen struct
(scalar, fixed array of those sizes, or one pointer level per dimension when a dimension is
variable) and its offset against the end of the field before it, so a table that disagrees
with lcm-gen's struct does not compile. TYPES.h declares rb_mf_<package>_<type> for each type and includes the lcm-gen headers.

Types whose wire form has strings or variable-length arrays (themselves or in a nested type)
decode through their checked decoder, <c type>_decode_checked in rb_msgcheck.h (msgs/README.md
says why); a type without one is an error here, not a decoder that trusts a length.

Fails (exit 1, "gen_fields.py: FILE: ..." on stderr, no output written) on anything it does not
understand: a line of lcm-gen's dump it cannot read (enums, a new construct, another lcm-gen),
a member type that is neither a primitive nor a struct of the files given, a struct that
contains itself, a length field that is not an integer, more than RB_MF_MAX_DIM dimensions, a
file whose struct is not named after it. lcm-gen's own errors (syntax, a duplicate member, a
length declared after its array) are passed on with its message.

For test_msgfields' negative controls only: --omit TYPE.FIELD leaves one field out of the table
(its layout check then fails to compile), --no-layout-check drops the layout checks (so that
such a table compiles, and rtbush-log2csv built with it must fail the test).
"""
import argparse
import os
import re
import subprocess
import sys

MAX_DIM = 8  # RB_MF_MAX_DIM in rb_msgfields.h

# LCM primitive -> (rb_mf_kind, C element type as lcm-gen 1.3.1 declares it)
PRIMITIVES = {
    "int8_t": ("RB_MF_INT8", "int8_t"),
    "int16_t": ("RB_MF_INT16", "int16_t"),
    "int32_t": ("RB_MF_INT32", "int32_t"),
    "int64_t": ("RB_MF_INT64", "int64_t"),
    "float": ("RB_MF_FLOAT", "float"),
    "double": ("RB_MF_DOUBLE", "double"),
    "boolean": ("RB_MF_BOOLEAN", "int8_t"),
    "byte": ("RB_MF_BYTE", "uint8_t"),
    "string": ("RB_MF_STRING", "char *"),
}
LENGTH_TYPES = ("int8_t", "int16_t", "int32_t", "int64_t")

STRUCT_RE = re.compile(r"^struct ([A-Za-z_][A-Za-z0-9_.]*) \[hash=0x-?[0-9a-fA-F]+\]$")
MEMBER_RE = re.compile(r"^\t([A-Za-z_][A-Za-z0-9_.]*) +([A-Za-z_][A-Za-z0-9_]*)((?: \[ \((?:const|var)\) [A-Za-z0-9_]+ \])*)$")
DIM_RE = re.compile(r" \[ \((const|var)\) ([A-Za-z0-9_]+) \]")
IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class GenError(Exception):
    pass


def source_line(path, word):
    """file:line of the first line of path that has word, for messages; else file."""
    try:
        with open(path, encoding="utf-8") as f:
            for k, line in enumerate(f, 1):
                if re.search(r"\b%s\b" % re.escape(word), line.split("//")[0]):
                    return "%s:%d" % (path, k)
    except OSError:
        pass
    return path


def dump_of(lcm_gen, path):
    """lcm-gen -d: its parse of one file, as text; its own error when it refuses the file."""
    try:
        p = subprocess.run([lcm_gen, "-d", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True)
    except OSError as e:
        raise GenError("%s: cannot run %s: %s" % (path, lcm_gen, e))
    out = p.stdout + p.stderr
    # lcm-gen 1.3.1 prints its parse errors on stdout and exits 1
    if p.returncode != 0:
        msg = " / ".join(l.strip() for l in out.strip().splitlines() if l.strip())
        raise GenError("%s: lcm-gen refuses it: %s" % (path, msg or "exit %d" % p.returncode))
    return p.stdout


def parse_dump(path, text):
    """[(full_name, [member...])] from lcm-gen -d's dump; member = dict(type, name, dims)."""
    structs = []
    cur = None
    for k, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        m = STRUCT_RE.match(line)
        if m:
            cur = (m.group(1), [])
            structs.append(cur)
            continue
        m = MEMBER_RE.match(line)
        if m and cur is not None:
            dims = [(kind, val) for kind, val in DIM_RE.findall(m.group(3))]
            cur[1].append({"type": m.group(1), "name": m.group(2), "dims": dims})
            continue
        if line.startswith("enum "):
            raise GenError("%s: %s: enums are not supported (use integer constants)" %
                           (source_line(path, line.split()[1].split(".")[-1]), line.strip()))
        raise GenError("%s: line %d of `lcm-gen -d %s` is not understood: %r "
                       "(another lcm-gen, or a construct gen_fields.py does not know)" %
                       (path, k, os.path.basename(path), line))
    if not structs:
        raise GenError("%s: no struct in it" % path)
    return structs


def c_name(full):
    return full.replace(".", "_")


def resolve(types, full_struct, tname):
    """A member's type: a primitive name, or the full name of a struct of the files given."""
    if tname in PRIMITIVES:
        return tname
    if tname in types:
        return tname
    pkg = full_struct.rsplit(".", 1)[0] if "." in full_struct else ""
    q = pkg + "." + tname if pkg else tname
    if q in types:
        return q
    return None


def check_types(types, files):
    for full, t in types.items():
        names = [m["name"] for m in t["members"]]
        for i, m in enumerate(t["members"]):
            where = source_line(t["file"], m["name"])
            r = resolve(types, full, m["type"])
            if r is None:
                raise GenError("%s: %s.%s: type %s is neither an LCM primitive nor a struct of "
                               "the files given (%s)" %
                               (where, full, m["name"], m["type"],
                                ", ".join(sorted(os.path.basename(f) for f in files))))
            m["rtype"] = r
            if len(m["dims"]) > MAX_DIM:
                raise GenError("%s: %s.%s: %d dimensions, at most %d" %
                               (where, full, m["name"], len(m["dims"]), MAX_DIM))
            for kind, val in m["dims"]:
                if kind == "const":
                    if not val.isdigit() or int(val) < 1:
                        raise GenError("%s: %s.%s: dimension %s is not a positive integer" %
                                       (where, full, m["name"], val))
                else:
                    j = names.index(val) if val in names[:i] else -1
                    if j < 0:
                        raise GenError("%s: %s.%s: length field %s is not a member before it" %
                                       (where, full, m["name"], val))
                    lt = t["members"][j]
                    if lt["type"] not in LENGTH_TYPES or lt["dims"]:
                        raise GenError("%s: %s.%s: length field %s is %s%s, not an integer" %
                                       (where, full, m["name"], val, lt["type"],
                                        "[]" if lt["dims"] else ""))
    # a struct may hold another only by value when that does not come back to itself
    def walk(full, stack):
        if full in stack:
            raise GenError("%s: %s contains itself (%s)" %
                           (types[full]["file"], full, " -> ".join(stack + [full])))
        for m in types[full]["members"]:
            if m["rtype"] in types and not any(k == "var" for k, _ in m["dims"]):
                walk(m["rtype"], stack + [full])
    for full in types:
        walk(full, [])


def needs_checked(types, full, seen=()):
    """Strings or variable-length arrays anywhere in its wire form."""
    for m in types[full]["members"]:
        if m["rtype"] == "string" or any(k == "var" for k, _ in m["dims"]):
            return True
        if m["rtype"] in types and m["rtype"] not in seen:
            if needs_checked(types, m["rtype"], seen + (full,)):
                return True
    return False


def elem_ctype(types, m):
    if m["rtype"] in types:
        return c_name(m["rtype"])
    return PRIMITIVES[m["rtype"]][1]


def stars(e, n):
    """e with n pointer levels: "double **", "char ***"."""
    return e + "*" * n if e.endswith("*") else e + " " + "*" * n


def pointer_to_member_type(types, m):
    """The C type of &((T *)0)->member, for the _Generic check."""
    e = elem_ctype(types, m)
    dims = m["dims"]
    if not dims:
        return stars(e, 1)
    if any(k == "var" for k, _ in dims):
        return stars(e, len(dims) + 1)
    return "%s (*)%s" % (e, "".join("[%s]" % v for _, v in dims))


def member_ctype(types, m):
    """The member's own C type, for _Alignof."""
    e = elem_ctype(types, m)
    dims = m["dims"]
    if not dims:
        return e
    if any(k == "var" for k, _ in dims):
        return stars(e, len(dims))
    return e  # an array aligns as its element


def generate(types, order, msgcheck, msgcheck_text, omit, layout_check):
    out_c = []
    w = out_c.append
    w("/* Generated by msgs/gen_fields.py from %s: do not edit. */" %
      ", ".join(os.path.basename(types[f]["file"]) for f in order))
    w("#include <stddef.h>")
    w("#include <stdint.h>")
    w("")
    w('#include "%s"' % os.path.basename(msgcheck))
    w('#include "rb_msgfields.h"')
    w('#include "rb_msgfields_types.h"')
    for f in order:
        w('#include "%s.h"' % c_name(f))
    w("")
    w("#define RB_MF_ALIGN_UP(x, a) (((x) + (a)-1) / (a) * (a))")
    w("")
    for f in order:
        t = types[f]
        cn = c_name(f)
        members = [m for m in t["members"] if "%s.%s" % (f.split(".")[-1], m["name"]) != omit]
        names = [m["name"] for m in t["members"]]
        kept = [m["name"] for m in members]
        checked = needs_checked(types, f)
        if checked and not re.search(r"\b%s_decode_checked\s*\(" % re.escape(cn), msgcheck_text):
            raise GenError("%s: %s has strings or variable-length arrays, so it must be decoded "
                           "through %s_decode_checked, which %s does not declare: "
                           "add it to msgs/rb_msgcheck.c (msgs/README.md)" %
                           (t["file"], f, cn, os.path.basename(msgcheck)))
        w("/* ---- %s (%s) */" % (f, os.path.basename(t["file"])))
        for m in members:
            if not m["dims"]:
                continue
            ds = []
            for kind, val in m["dims"]:
                if kind == "const":
                    ds.append("{%s, -1, 0, RB_MF_INT8}" % val)
                elif val in kept:
                    lt = PRIMITIVES[t["members"][names.index(val)]["type"]][0]
                    ds.append("{0, %d, offsetof(%s, %s), %s}" % (kept.index(val), cn, val, lt))
                else:
                    raise GenError("--omit %s: %s.%s is sized by it" % (omit, f, m["name"]))
            w("static const rb_mf_dim dims_%s_%s[] = {%s};" % (cn, m["name"], ", ".join(ds)))
        w("static const rb_mf_field fields_%s[] = {" % cn)
        for m in members:
            kind = "RB_MF_STRUCT" if m["rtype"] in types else PRIMITIVES[m["rtype"]][0]
            nd = len(m["dims"])
            var = 1 if any(k == "var" for k, _ in m["dims"]) else 0
            w("    {\"%s\", %s, offsetof(%s, %s), sizeof(%s), %d, %d, %s, %s}," %
              (m["name"], kind, cn, m["name"], elem_ctype(types, m), nd, var,
               "dims_%s_%s" % (cn, m["name"]) if nd else "NULL",
               "&rb_mf_%s" % c_name(m["rtype"]) if m["rtype"] in types else "NULL"))
        w("};")
        # each field's C type in lcm-gen's struct, and its offset right after the one before it
        prev = None
        for m in members:
            w("_Static_assert(_Generic(&((%s *)0)->%s, %s: 1, default: 0),\n"
              "               \"%s.%s: lcm-gen's struct does not have it as %s\");" %
              (cn, m["name"], pointer_to_member_type(types, m), f, m["name"],
               pointer_to_member_type(types, m)))
            if layout_check:
                if prev is None:
                    w("_Static_assert(offsetof(%s, %s) == 0, \"%s.%s is not the first member\");" %
                      (cn, m["name"], f, m["name"]))
                else:
                    w("_Static_assert(offsetof(%s, %s) == RB_MF_ALIGN_UP(offsetof(%s, %s) + "
                      "sizeof(((%s *)0)->%s), _Alignof(%s)),\n"
                      "               \"%s: a member of lcm-gen's struct between %s and %s is not "
                      "in the table\");" %
                      (cn, m["name"], cn, prev["name"], cn, prev["name"],
                       member_ctype(types, m), f, prev["name"], m["name"]))
            prev = m
        if layout_check and prev is not None:
            w("_Static_assert(sizeof(%s) == RB_MF_ALIGN_UP(offsetof(%s, %s) + "
              "sizeof(((%s *)0)->%s), _Alignof(%s)),\n"
              "               \"%s: a member of lcm-gen's struct after %s is not in the table\");" %
              (cn, cn, prev["name"], cn, prev["name"], cn, f, prev["name"]))
        if checked:
            w("static int decode_%s(const void *buf, int size, void *m)\n{\n"
              "    return %s_decode_checked(buf, size, m);\n}" % (cn, cn))
        else:
            w("static int decode_%s(const void *buf, int size, void *m)\n{\n"
              "    return %s_decode(buf, 0, size, m);\n}" % (cn, cn))
        w("static void cleanup_%s(void *m)\n{\n    %s_decode_cleanup(m);\n}" % (cn, cn))
        w("static int encode_%s(void *buf, int size, const void *m)\n{\n"
          "    return %s_encode(buf, 0, size, m);\n}" % (cn, cn))
        w("static int encoded_size_%s(const void *m)\n{\n    return %s_encoded_size(m);\n}" %
          (cn, cn))
        w("const rb_mf_type rb_mf_%s = {\"%s\", \"%s\", \"%s\", sizeof(%s), %d, fields_%s,\n"
          "    __%s_get_hash, %d, decode_%s, cleanup_%s, encode_%s, encoded_size_%s};" %
          (cn, f.split(".")[-1], f, cn, cn, len(members), cn, cn, 1 if checked else 0, cn, cn,
           cn, cn))
        w("")
    w("const rb_mf_type *const rb_mf_types[] = {%s};" %
      ", ".join("&rb_mf_%s" % c_name(f) for f in order))
    w("const int rb_mf_ntypes = %d;" % len(order))

    out_h = ["/* Generated by msgs/gen_fields.py: do not edit. The types of msgs/rtbush/<type>.lcm as",
             " * field tables (rb_msgfields.h), also in rb_mf_types[], and their lcm-gen headers. */",
             "#ifndef RB_MSGFIELDS_TYPES_H", "#define RB_MSGFIELDS_TYPES_H", "",
             '#include "rb_msgfields.h"'] + ['#include "%s.h"' % c_name(f) for f in order] + [
             "", "#ifdef __cplusplus", 'extern "C" {', "#endif"]
    for f in order:
        out_h.append("extern const rb_mf_type rb_mf_%s; /* %s */" % (c_name(f), f))
    out_h += ["#ifdef __cplusplus", "}", "#endif", "#endif"]
    return "\n".join(out_c) + "\n", "\n".join(out_h) + "\n"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lcm-gen", default="lcm-gen")
    ap.add_argument("--msgcheck", required=True, help="rb_msgcheck.h (the checked decoders)")
    ap.add_argument("--out-c", required=True)
    ap.add_argument("--out-h", required=True)
    ap.add_argument("--omit", help="TYPE.FIELD to leave out (negative control only)")
    ap.add_argument("--no-layout-check", action="store_true", help="(negative control only)")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args(argv)
    try:
        types, order = {}, []
        for path in a.files:
            stem = os.path.splitext(os.path.basename(path))[0]
            structs = parse_dump(path, dump_of(a.lcm_gen, path))
            for full, members in structs:
                if full in types:
                    raise GenError("%s: %s is defined again (first in %s)" %
                                   (path, full, types[full]["file"]))
                types[full] = {"file": path, "members": members}
                order.append(full)
            if stem not in [s.split(".")[-1] for s, _ in structs]:
                raise GenError("%s: expected struct %s (one type per file, named after it)" %
                               (path, stem))
        check_types(types, a.files)
        if a.omit and not any("%s.%s" % (f.split(".")[-1], m["name"]) == a.omit
                              for f in order for m in types[f]["members"]):
            raise GenError("--omit %s: no such field" % a.omit)
        try:
            with open(a.msgcheck, encoding="utf-8") as f:
                msgcheck_text = f.read()
        except OSError as e:
            raise GenError("%s: %s" % (a.msgcheck, e.strerror))
        order.sort(key=lambda f: c_name(f))
        c_text, h_text = generate(types, order, a.msgcheck, msgcheck_text, a.omit,
                                  not a.no_layout_check)
    except GenError as e:
        sys.stderr.write("gen_fields.py: %s\n" % e)
        return 1
    for path, text in ((a.out_c, c_text), (a.out_h, h_text)):
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
