#!/usr/bin/env python3
"""test_mjcf_car.py BENCH_MJCF ROOT: the MuJoCo MJCF of the paper car (bench/mjcf/mjcf_car.c),
checked without MuJoCo: written by bench_mjcf for the ideal and bushing variants, parsed with
python's XML parser and compared with config/vehicles/paper_car.yaml (read here with regular
expressions, so that the test needs no YAML module): one MJCF body per model body (the mirror
included) plus the rack, each body's mass and principal inertia the file's (the chassis less the
rack's mass, MJ6), every body's world position within 5 cm of the file's design position (the
MJCF pose is the settled start), the degrees of freedom and closures of the tree, and in the
bushing variant the arm pivots' stiffness and damping from the laws rb_radial, rb_axial (MJ2)."""
import math
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)


def yaml_bodies(path):
    """name -> (mass, [Ixx, Iyy, Izz], [x, y, z], mirror) from the bodies: section"""
    text = open(path).read()
    sec = text.split("\nbodies:\n", 1)[1].split("\njoints:\n", 1)[0]
    out = {}
    for chunk in re.split(r"\n  - ", "\n" + sec)[1:]:
        name = re.search(r"name:\s*([A-Za-z0-9_]+)", chunk).group(1)
        mass = float(re.search(r"mass:\s*([-0-9.e]+)", chunk).group(1))
        inert = [float(v) for v in re.search(r"inertia:\s*\[([^\]]*)\]", chunk).group(1).split(",")]
        pos = [float(v) for v in re.search(r"position:\s*\[([^\]]*)\]", chunk).group(1).split(",")]
        out[name] = (mass, inert, pos, "mirror: true" in chunk)
    res = {}
    for n, (m, i, p, mir) in out.items():
        res[n] = (m, i, p)
        if mir:
            res[n[:-2] + "_r"] = (m, i, [p[0], -p[1], p[2]])
    return res


def qmul(a, b):
    return [a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]]


def qrot(q, v):
    p = qmul(qmul(q, [0.0] + list(v)), [q[0], -q[1], -q[2], -q[3]])
    return p[1:]


def walk(el, pos, quat, out):
    for b in el.findall("body"):
        p = [float(v) for v in b.get("pos").split()]
        q = [float(v) for v in b.get("quat").split()]
        wp = [a + c for a, c in zip(pos, qrot(quat, p))]
        wq = qmul(quat, q)
        out[b.get("name")] = (b, wp, wq)
        walk(b, wp, wq, out)


def main():
    exe, root = sys.argv[1], sys.argv[2]
    model = yaml_bodies(os.path.join(root, "config/vehicles/paper_car.yaml"))
    check(len(model) == 17, "paper_car.yaml has 17 bodies with the mirror (got %d)" % len(model))
    total = sum(m for m, _, _ in model.values())
    with tempfile.TemporaryDirectory(prefix="test_mjcf_car.") as tmp:
        r = subprocess.run([exe, root, tmp], capture_output=True, text=True, timeout=60)
        check(r.returncode == 0, "bench_mjcf exits 0 (got %d: %s)" % (r.returncode, r.stderr))
        for variant, ndof in (("ideal", 31), ("bushing", 51)):
            path = os.path.join(tmp, "paper_car_%s.xml" % variant)
            if not os.path.exists(path):
                check(False, "%s written" % path)
                continue
            doc = ET.parse(path).getroot()
            bodies = {}
            walk(doc.find("worldbody"), [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], bodies)
            check(set(bodies) == set(model) | {"rack"},
                  "%s: the bodies are the model's and the rack (extra %s, missing %s)" %
                  (variant, sorted(set(bodies) - set(model) - {"rack"}),
                   sorted(set(model) - set(bodies))))
            rack = float(bodies["rack"][0].find("inertial").get("mass")) if "rack" in bodies else 0
            check(abs(rack - 1.0) < 1e-12, "%s: rack mass 1 kg (got %g)" % (variant, rack))
            mj_total = 0.0
            for n, (m, inert, pos) in model.items():
                if n not in bodies:
                    continue
                b, wp, _ = bodies[n]
                ie = b.find("inertial")
                mm = float(ie.get("mass"))
                mj_total += mm
                want = m - rack if n == "chassis" else m
                check(abs(mm - want) < 1e-9, "%s: %s mass %g (model %g)" % (variant, n, mm, want))
                fi = [float(v) for v in ie.get("fullinertia").split()]
                check(all(abs(a - c) < 1e-12 for a, c in zip(fi[:3], inert)) and
                      all(v == 0 for v in fi[3:]),
                      "%s: %s inertia %s (model %s)" % (variant, n, fi, inert))
                d = math.dist(wp, pos)
                check(d < 0.05, "%s: %s at %s, %.4f m from the model's %s" % (variant, n, wp, d, pos))
            check(abs(mj_total + rack - total) < 1e-9,
                  "%s: total mass %g (model %g)" % (variant, mj_total + rack, total))
            dof = 0
            joints = {}
            for j in doc.iter("joint"):
                if j.get("name") is None or j.get("type") is None:
                    continue
                joints[j.get("name")] = j
                dof += 3 if j.get("type") == "ball" else 1
            dof += 6 * len(list(doc.iter("freejoint")))
            check(dof == ndof, "%s: %d degrees of freedom (expected %d)" % (variant, dof, ndof))
            eq = doc.find("equality")
            kinds = [e.tag for e in eq] if eq is not None else []
            check(kinds.count("connect") == 6 and kinds.count("tendon") == 2 and
                  kinds.count("joint") == 1,
                  "%s: 6 connects, 2 tendon and 1 joint equalities (got %s)" % (variant, kinds))
            if variant == "bushing":
                # MJ2: RB1 + RB2 (rb_radial 1.5e6 N/m, rb_axial 3.0e5 N/m, b = 0.01 s)
                for s in ("_l", "_r"):
                    for dof_, k in (("radial_y", 3.0e6), ("radial_z", 3.0e6), ("axial", 6.0e5)):
                        j = joints.get("arm_pivot%s_%s" % (s, dof_))
                        kk = float(j.get("stiffness")) if j is not None else 0
                        cc = float(j.get("damping")) if j is not None else 0
                        check(abs(kk - k) < 1e-6 * k and abs(cc - 0.01 * k) < 1e-6 * k,
                              "bushing: arm_pivot%s_%s stiffness %g damping %g (want %g, %g)"
                              % (s, dof_, kk, cc, k, 0.01 * k))
                    j = joints.get("rb3%s_radial_y" % s)
                    kk = float(j.get("stiffness")) if j is not None else 0
                    check(abs(kk - 6.99e6) < 0.01e6, "bushing: rb3%s radial %g (6.99e6)" % (s, kk))
            else:
                check("arm_pivot_l" in joints and joints["arm_pivot_l"].get("type") == "hinge",
                      "ideal: the arm pivot is one hinge")
    print("test_mjcf_car: %s" % ("FAILED (%d)" % len(FAILS) if FAILS else "ok"))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
