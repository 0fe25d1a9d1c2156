#!/usr/bin/env python3
"""check_layers.py [ROOT]: the include walls between rtbush's layers (docs/architecture.md).

Every `#include "..."` of the project's C sources is resolved to the header it names and the
layer that header belongs to; an include is allowed when the including file's layer may use the
header's layer (ALLOWED below) and the header is public there (PRIVATE headers only within
their own layer). A crossing that is neither allowed nor listed in tools/layers_debt.txt (the
crossings that existed when the check was written, each to be removed by issue 19's split)
fails the check, as does a debt entry that no longer occurs (so the list only shrinks).

Exit status: 0 clean, 1 a new crossing or a stale debt entry, 2 bad usage.
"""
import os
import re
import sys

# layer of a source file or header: the first matching folder prefix
LAYERS = [
    ("server/base/", "base"),
    ("server/engine/", "engine"),
    ("server/yaml/", "yaml"),
    ("server/scenario/", "scenario"),
    ("server/load/", "load"),
    ("server/car/", "car"),
    ("server/vehicle/", "vehicle"),
    ("server/rubber/", "rubber"),
    ("server/road/", "road"),
    ("server/rt/", "rt"),
    ("server/io/", "io"),
    ("server/auth/", "auth"),
    ("server/app/", "app"),
    ("server/tools/", "tools"),
    ("msgs/", "msgs"),
    ("clients/driver/model/", "driver_model"),
    ("clients/", "clients"),
    ("bench/", "bench"),
    ("fuzz/", "fuzz"),
    ("tests/", "tests"),
]

# who may include whom (besides itself). tests, bench and fuzz measure everything: they may use
# any layer's public headers, and the engine's private ones where a test needs them.
ALLOWED = {
    "base": set(),
    "engine": {"base"},
    "yaml": {"base", "io"},
    "scenario": {"base", "yaml"},
    "load": {"base", "engine", "io", "yaml"},
    "vehicle": {"base", "engine"},
    "car": {"base", "engine", "load", "io", "yaml", "scenario", "vehicle", "road"},
    "rubber": {"base"},
    "road": {"base", "io"},
    "rt": {"base"},
    "io": {"base"},
    "msgs": {"base"},
    "auth": {"base", "msgs"},
    "app": {"base", "engine", "load", "car", "rt", "io", "msgs", "auth", "yaml", "scenario",
            "vehicle", "driver_model"},
    "tools": {"base", "engine", "load", "car", "rubber", "road", "io", "msgs", "yaml", "scenario",
              "vehicle"},
    "driver_model": {"base", "yaml", "io"},
    "clients": {"base", "msgs", "auth", "io", "yaml", "clients", "scenario", "driver_model", "road"},
    "bench": {"*"},
    "fuzz": {"*"},
    "tests": {"*"},
}

# the layers whose public headers are in a folder of their own: the CMake target exports only
# that folder (PUBLIC include directory), the headers beside the sources are private to the layer
# and the compiler refuses them to a dependent (ctest test_layers_build)
PUBLIC_DIRS = {"engine": "server/engine/include/", "load": "server/load/include/",
               "app": "server/app/include/"}
# headers that only their own layer may include: in a PUBLIC_DIRS layer exactly the headers
# outside its include/ (the check fails when the two disagree)
PRIVATE = {"server/engine/rb_internal.h", "server/engine/rb_integrator.h",
           "server/load/load_internal.h", "server/road/road_internal.h",
           # rb_server's inside and its test hooks (docs/architecture.md, server/app by concern)
           "server/app/server_int.h", "server/app/rb_server_test.h",
           # rtbush-closedloop's core (its test is white-box)
           "server/app/closedloop.h",
           # the receive thread: only rb_server's inside uses it (and the fuzz target)
           "server/app/rb_rx.h"}
# the layers allowed to use private headers of others (white-box tests)
PRIVATE_OK = {"tests", "bench", "fuzz"}

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
SYSTEM = re.compile(r'^\s*#\s*include\s+<([^>]+)>', re.M)
# the engine knows no bus; nor do the loader, the car and the real-time kernel (rt knows no LCM)
NO_BUS = {"engine", "load", "car", "vehicle", "rt", "rubber", "road", "base", "yaml", "scenario",
          "driver_model"}


def layer_of(rel):
    # a test program beside the code it tests (clients/replay/test_replay_lockstep.c) is a test
    if os.path.basename(rel).startswith("test_") and rel.endswith(".c"):
        return "tests"
    for prefix, name in LAYERS:
        if rel.startswith(prefix):
            return name
    return None


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                           os.path.join(os.path.dirname(__file__), ".."))
    if not os.path.isdir(os.path.join(root, "server")):
        print("check_layers.py: %s is not the project root" % root, file=sys.stderr)
        return 2
    sources, headers = [], {}
    for top in ("server", "clients", "msgs", "bench", "fuzz", "tests"):
        for d, dirs, files in os.walk(os.path.join(root, top)):
            dirs[:] = [x for x in dirs if not x.startswith(".") and x != "build"]
            for f in files:
                rel = os.path.relpath(os.path.join(d, f), root)
                if f.endswith((".c", ".h")):
                    sources.append(rel)
                if f.endswith(".h"):
                    headers.setdefault(f, []).append(rel)
    # lcm-gen's headers (rtbush_*_t.h) are built from msgs/rtbush/*.lcm
    for lcm in os.listdir(os.path.join(root, "msgs", "rtbush")):
        if lcm.endswith(".lcm"):
            name = "rtbush_" + lcm[:-4] + ".h"
            headers.setdefault(name, []).append("msgs/" + name)
    debt_path = os.path.join(root, "tools", "layers_debt.txt")
    debt = set()
    if os.path.exists(debt_path):
        for line in open(debt_path):
            line = line.split("#", 1)[0].strip()
            if line:
                debt.add(line)
    seen_debt, bad = set(), []
    for rel in sorted(sources):
        src_layer = layer_of(rel)
        if src_layer is None:
            continue
        text = open(os.path.join(root, rel), errors="replace").read()
        if src_layer in NO_BUS:
            for m in SYSTEM.finditer(text):
                if m.group(1).startswith("lcm/"):
                    key = "%s -> <%s>" % (rel, m.group(1))
                    if key in debt:
                        seen_debt.add(key)
                    else:
                        bad.append("%s:%d: includes <%s> (%s knows no bus)" %
                                   (rel, text.count("\n", 0, m.start()) + 1, m.group(1),
                                    src_layer))
        for m in INCLUDE.finditer(text):
            inc = m.group(1)
            line = text.count("\n", 0, m.start()) + 1
            # resolve: relative to the file first, then by name
            cand = os.path.normpath(os.path.join(os.path.dirname(rel), inc))
            if os.path.exists(os.path.join(root, cand)):
                target = cand
            else:
                base = os.path.basename(inc)
                opts = headers.get(base, [])
                if not opts:
                    continue  # a system or third-party header
                target = opts[0]
            tl = layer_of(target)
            if tl is None:
                continue
            ok = tl == src_layer or "*" in ALLOWED[src_layer] or tl in ALLOWED[src_layer]
            if target in PRIVATE and tl != src_layer and src_layer not in PRIVATE_OK:
                ok = False
            if target == rel:
                ok = True
            if ok:
                continue
            key = "%s -> %s" % (rel, target)
            if key in debt:
                seen_debt.add(key)
                continue
            why = ("private to %s" % tl) if target in PRIVATE else ("%s may not use %s" % (src_layer, tl))
            bad.append("%s:%d: includes %s (%s)" % (rel, line, target, why))
    # PRIVATE and the public header folders agree
    all_headers = {h for hs in headers.values() for h in hs if os.path.exists(os.path.join(root, h))}
    for h in sorted(all_headers):
        tl = layer_of(h)
        if tl in PUBLIC_DIRS and not h.startswith(PUBLIC_DIRS[tl]) and h not in PRIVATE:
            bad.append("%s: a header of %s outside %s, not listed in PRIVATE (move it to the "
                       "public folder, or list it)" % (h, tl, PUBLIC_DIRS[tl]))
    for h in sorted(PRIVATE):
        tl = layer_of(h)
        pub = PUBLIC_DIRS.get(tl, "") + os.path.basename(h)
        if tl in PUBLIC_DIRS and pub in all_headers:
            bad.append("%s: private (PRIVATE lists %s), but in the public folder" % (pub, h))
    stale = sorted(debt - seen_debt)
    for b in bad:
        print("check_layers.py: " + b)
    for s in stale:
        print("check_layers.py: tools/layers_debt.txt lists '%s', which no longer occurs: "
              "remove the line" % s)
    print("check_layers.py: %d sources, %d known crossings left (tools/layers_debt.txt), "
          "%d new, %d stale" % (len(sources), len(seen_debt), len(bad), len(stale)))
    return 1 if bad or stale else 0


if __name__ == "__main__":
    sys.exit(main())
