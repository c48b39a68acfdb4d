#!/usr/bin/env python3
"""Hostile-but-realistic bad input against higs_infer, tabulated.

Usage: tools/reliability/hostile_inputs.py [--bin build/bin] [--json out.json]

Builds a tiny map with the executables, then runs every case below and
classifies its outcome against the error contract: a failure must exit 1
with one line on stderr; nothing may crash (signal), hang (timeout), grow
past 2 GiB of resident memory, change an input file, or succeed silently
where the input is wrong. Prints one table row per category and writes the
per-case results as JSON.
"""
import argparse
import hashlib
import json
import os
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time

TIMEOUT_S = 120
RSS_LIMIT_KB = 2 * 1024 * 1024
TINY = ["--set", "synth.render.width=48", "--set", "synth.render.height=32",
        "--set", "map.mapping.frames_per_batch=3", "--set", "map.mapping.min_rays_per_epoch=0",
        "--set", "map.metrics.num_samples=20000", "--set", "map.mesh_voxel_m=0.05"]


def digest(path):
    if not os.path.isfile(path):
        return None
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def run(argv, watch=()):
    """Runs argv; returns (rc or -signal, stderr text, seconds, max RSS kB, changed inputs)."""
    before = {p: digest(p) for p in watch}
    t0 = time.time()
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _, err = p.communicate(timeout=TIMEOUT_S)
        status = p.returncode
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
        status = "timeout"
    seconds = time.time() - t0
    # Peak resident memory of all children so far (kB): it rises past the
    # limit only in the case whose process grew that large.
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    changed = [w for w in watch if digest(w) != before[w]]
    return status, err.decode(errors="replace"), seconds, rss, changed


class Sweep:
    def __init__(self, binary, work):
        self.bin = binary
        self.work = work
        self.results = []
        self.peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss

    def case(self, category, name, args, expect="error", watch=(), check=None):
        argv = [self.bin] + args
        status, err, seconds, rss, changed = run(argv, watch)
        lines = [l for l in err.splitlines() if l.strip()]
        verdict = "ok"
        if status == "timeout":
            verdict = "hang"
        elif rss > RSS_LIMIT_KB and rss > self.peak_kb:
            verdict = "unbounded"
        elif status < 0 or status >= 128:
            verdict = "crash"
        elif changed:
            verdict = "data lost"
        elif expect == "error":
            if status == 0:
                verdict = "silent"
            elif status != 1 or len(lines) != 1 or ": error: " not in lines[0]:
                verdict = "bad error"
        elif expect == "error or same":  # a harmless flip may load, but must answer as before
            if status == 0 and not check():
                verdict = "silent"
            elif status != 0 and (status != 1 or len(lines) != 1 or ": error: " not in lines[0]):
                verdict = "bad error"
        elif expect == "ok":
            if status != 0:
                verdict = "bad error"
            elif check is not None and not check():
                verdict = "silent"
        self.peak_kb = max(self.peak_kb, rss)
        self.results.append({"category": category, "case": name, "status": status, "verdict": verdict,
                             "seconds": round(seconds, 2), "stderr": err[-400:]})
        mark = "" if verdict == "ok" else "   <-- " + verdict
        print(f"  [{category}] {name}: exit {status}{mark}", flush=True)

    def path(self, name):
        return os.path.join(self.work, name)

    def write(self, name, data):
        p = self.path(name)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, "wb") as f:
            f.write(data if isinstance(data, bytes) else data.encode())
        return p


def npy_bytes(shape, descr="<f4", payload=None, header_override=None):
    header = header_override or "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, shape)
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    data = b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode()
    return data + (payload if payload is not None else b"\x00" * 48)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    infer = os.path.abspath(os.path.join(a.bin, "higs_infer"))
    work = tempfile.mkdtemp(prefix="higs_hostile_")
    s = Sweep(infer, work)
    q = ["--quiet"]
    env_ok = subprocess.run([infer, "--quiet", "map", "--dataset", "synth:4:6", "--epochs", "2", "--out",
                             s.path("run")] + TINY, capture_output=True)
    if env_ok.returncode != 0:
        sys.exit("could not build the fixture map: " + env_ok.stderr.decode())
    s.peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    m = s.path("run/map.higs")
    good = open(m, "rb").read()
    mesh = s.path("run/mesh.ply")
    s.write("pts.txt", "0 0 0\n1 1 1\n")

    # --- map files -------------------------------------------------------
    for frac in [0.0, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99]:
        p = s.write(f"trunc_{frac}.higs", good[: int(len(good) * frac)])
        s.case("map file", f"truncated to {frac:.0%}", q + ["mesh", "--map", p, "--out", s.path("m.ply")])
    # Flipped maps are queried at every vertex of the map's mesh, so that a
    # flip in the features near the surface changes the answer; the same for
    # the map in compact storage (8-bit features, occupancy bits).
    def bit_flips(label, path, flips, stride, offset):
        data = open(path, "rb").read()
        ref = s.path(f"{label}_ref.csv")
        subprocess.run([infer, "--quiet", "query", "--map", path, "--points", mesh, "--no-gradient", "--out", ref],
                       capture_output=True, check=True)
        reference = open(ref).read()
        for k in range(flips):
            b = bytearray(data)
            b[(k * stride + offset) % len(b)] ^= 1 << (k % 8)
            p = s.write(f"{label}_flip_{k}.higs", bytes(b))
            s.case("map file", f"{label} bit flip {k}", q + ["query", "--map", p, "--points", mesh, "--no-gradient",
                                                             "--out", s.path("q.csv")], expect="error or same",
                   check=lambda: open(s.path("q.csv")).read() == reference)

    bit_flips("exact", m, 24, 7919, 13)
    cm = s.path("compact.higs")
    subprocess.run([infer, "--quiet", "compact", "--map", m, "--out", cm], capture_output=True, check=True)
    bit_flips("compact", cm, 12, 7907, 29)
    s.case("map file", "a PLY as map", q + ["mesh", "--map", mesh, "--out", s.path("m.ply")])
    s.case("map file", "a folder as map", q + ["mesh", "--map", s.path("run"), "--out", s.path("m.ply")])
    s.case("map file", "missing map", q + ["mesh", "--map", s.path("none.higs"), "--out", s.path("m.ply")])
    s.case("map file", "empty map", q + ["mesh", "--map", s.write("empty.higs", b""), "--out", s.path("m.ply")])

    # --- weights ---------------------------------------------------------
    s.case("weights", "map as decoder", q + ["mesh", "--map", m, "--decoder", m, "--out", s.path("m.ply")])
    s.case("weights", "mesh as decoder", q + ["mesh", "--map", m, "--decoder", mesh, "--out", s.path("m.ply")])
    subprocess.run([infer, "--quiet", "export", "--map", m, "--out", s.path("ts.pt")], capture_output=True)
    s.case("weights", "TorchScript as decoder", q + ["mesh", "--map", m, "--decoder", s.path("ts.pt"), "--out",
                                                     s.path("m.ply")])
    s.case("weights", "truncated decoder", q + ["mesh", "--map", m, "--decoder",
                                                 s.write("tdec.pt", open("weights/sdf_decoder.pt", "rb").read()[:500]),
                                                 "--out", s.path("m.ply")])

    # --- points files ----------------------------------------------------
    texts = {"letters in a row": "5 8 1abc\n", "two numbers": "1 2\n", "header only": "x y z\n",
             "empty": "", "binary garbage": "\x00\x01\x02\xff" * 10,
             "bad second row": "0 0 0\n1 x 2\n"}
    for name, text in texts.items():
        p = s.write("p_" + name.replace(" ", "_") + ".txt", text)
        s.case("points", name, q + ["query", "--map", m, "--points", p, "--out", s.path("q.csv")])
    # Further columns (e.g. LiDAR intensity) are documented as ignored.
    s.case("points", "four numbers (x y z + intensity)", q + ["query", "--map", m, "--points",
                                                              s.write("p4.txt", "1 2 3 4\n"), "--out", s.path("q4.csv")],
           expect="ok")
    s.case("points", "npy [4,2]", q + ["query", "--map", m, "--points", s.write("p42.npy", npy_bytes("(4, 2)", payload=b"\0" * 32)),
                                       "--out", s.path("q.csv")])
    s.case("points", "npy int32", q + ["query", "--map", m, "--points",
                                       s.write("pi.npy", npy_bytes("(4, 3)", "<i4")), "--out", s.path("q.csv")])
    s.case("points", "npy lying shape", q + ["query", "--map", m, "--points",
                                             s.write("plie.npy", npy_bytes("(4000000000000, 3)")), "--out", s.path("q.csv")])
    s.case("points", "npy huge digits", q + ["query", "--map", m, "--points",
                                             s.write("pdig.npy", npy_bytes("(99999999999999999999999, 3)")), "--out",
                                             s.path("q.csv")])
    s.case("points", "npy truncated", q + ["query", "--map", m, "--points",
                                           s.write("ptr.npy", npy_bytes("(4, 3)")[:60]), "--out", s.path("q.csv")])
    s.case("points", "PLY lying vertex count", q + ["query", "--map", m, "--points", s.write(
        "plie.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n" + "\0" * 24), "--out", s.path("q.csv")])
    # Points the map knows nothing about: answered, and marked.
    p = s.write("outside.txt", "1e6 1e6 1e6\nnan 0 0\ninf 0 0\n")

    def marked():
        rows = [l.split(",") for l in open(s.path("qo.csv")) if l[0].isdigit() or l[0] in "-ni"]
        return len(rows) == 3 and all(r[3].strip().lower() == "nan" for r in rows)
    s.case("points", "outside / nan / inf answered as nan", q + ["query", "--map", m, "--points", p, "--out",
                                                                 s.path("qo.csv")], expect="ok", check=marked)

    # --- meshes for eval -------------------------------------------------
    def ply(vertices, faces, header_count=None):
        h = "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % (
            header_count if header_count is not None else len(vertices))
        h += "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(faces)
        return h + "".join("%s %s %s\n" % v for v in vertices) + "".join("3 %d %d %d\n" % f for f in faces)
    tri = [("0", "0", "0"), ("1", "0", "0"), ("0", "1", "0")]
    gt = s.write("gt.ply", ply(tri, [(0, 1, 2)]))
    for name, verts in {"nan vertex": [tri[0], ("nan", "0", "0"), tri[2]],
                        "inf vertex": [tri[0], ("inf", "0", "0"), tri[2]]}.items():
        p = s.write(name.replace(" ", "_") + ".ply", ply(verts, [(0, 1, 2)]))
        s.case("eval", name + " in --mesh", q + ["eval", "--mesh", p, "--gt", gt, "--out", s.path("e.json")])
        s.case("eval", name + " in --gt", q + ["eval", "--mesh", gt, "--gt", p, "--out", s.path("e.json")])
    s.case("eval", "face index out of range", q + ["eval", "--mesh", s.write("oor.ply", ply(tri, [(0, 1, 7)])),
                                                   "--gt", gt, "--out", s.path("e.json")])
    # An empty reconstruction is a valid input: it scores F = 0, distances null.
    s.case("eval", "empty mesh scores zero", q + ["eval", "--mesh", s.write("none.ply", ply([], [])), "--gt", gt,
                                                  "--out", s.path("e0.json")], expect="ok",
           check=lambda: json.load(open(s.path("e0.json")))["fscore"] == 0.0)
    s.case("eval", "lying vertex count", q + ["eval", "--mesh", s.write("lie.ply", ply(tri, [], 10 ** 9)), "--gt",
                                              gt, "--out", s.path("e.json")])

    # --- configs and sizes -----------------------------------------------
    base = q + ["map", "--out", s.path("cfg_out"), "--dataset", "synth:1:2"]
    for name, sets in {"unknown key": ["map.mapping.epochz=3"], "wrong type": ["map.mapping.epochs=\"ten\""],
                       "negative epochs": ["map.mapping.epochs=-4"], "zero voxel": ["map.mesh_voxel_m=0"],
                       "rays 1e8": ["map.mapping.sampling.rays_per_frame=100000000"],
                       "rays 1e9": ["map.mapping.sampling.rays_per_frame=1000000000"],
                       "rays beyond int": ["map.mapping.sampling.rays_per_frame=10000000000"],
                       "nan truncation": ["map.mapping.loss.truncation_m=nan"],
                       "bad JSON value": ["map.mapping.epochs=[1,"]}.items():
        s.case("config", name, base + sum([["--set", x] for x in sets], []))
    s.case("config", "1 cm dense level, 2 GB budget", base + TINY + ["--memory-budget", "2", "--set",
                                                                     'map.mapping.grid.levels=[{"voxel_size_m":0.5,"feature_dim":4,"sparse":false},{"voxel_size_m":0.01,"feature_dim":4,"sparse":false}]'])
    s.case("config", "config file is not JSON", q + ["map", "--config", s.write("bad.json", "{ map: 1"), "--dataset",
                                                     "synth:1:2", "--out", s.path("cfg_out")])
    s.case("config", "config number overflow", q + ["map", "--config", s.write("big.json", '{"map": {"max_frames": 1e999}}'),
                                                    "--dataset", "synth:1:2", "--out", s.path("cfg_out")])

    # --- datasets --------------------------------------------------------
    for spec in ["synth:x", "synth:-1", "synth:1:0", "synth:1:2000000000", "tum:" + s.path("nothing"),
                 "7scenes:" + s.path("run"), "kitti:" + mesh, s.path("nothing"), ""]:
        s.case("dataset", repr(spec), q + ["map", "--dataset", spec, "--out", s.path("ds_out")])

    # --- outputs ---------------------------------------------------------
    s.case("outputs", "mesh --out = --map", q + ["mesh", "--map", m, "--out", m], watch=[m])
    s.case("outputs", "query --out = --points", q + ["query", "--map", m, "--points", s.path("pts.txt"), "--out",
                                                     s.path("pts.txt")], watch=[s.path("pts.txt")])
    s.case("outputs", "export --out = --map", q + ["export", "--map", m, "--out", m], watch=[m])
    s.case("outputs", "compact --out = --map", q + ["compact", "--map", m, "--out", m], watch=[m])
    s.case("outputs", "align --out = --map", q + ["align", "--map", m, "--out", m], watch=[m])
    s.case("outputs", "eval --out = --gt", q + ["eval", "--mesh", gt, "--gt", gt, "--out", gt], watch=[gt])
    s.write("file", "x")
    s.case("outputs", "map --out below a file", q + ["map", "--dataset", "synth:1:2", "--out", s.path("file/o")])
    s.case("outputs", "mesh --out below a file", q + ["mesh", "--map", m, "--out", s.path("file/m.ply")])
    s.write("mine/notes.txt", "keep")
    s.case("outputs", "map --out = a user's folder", q + ["map", "--dataset", "synth:1:2", "--out", s.path("mine")],
           watch=[s.path("mine/notes.txt")])
    s.case("outputs", "localize --out holds --map", q + ["localize", "--map", m, "--dataset", "synth:4:2", "--out",
                                                         s.path("run")], watch=[m])

    # --- arguments -------------------------------------------------------
    for name, args in {"unknown flag": ["--no-such-flag"], "unknown command": ["fly"],
                       "missing --map": ["mesh", "--out", s.path("m.ply")], "threads abc": ["--threads", "abc", "mesh"],
                       "negative voxel": ["mesh", "--map", m, "--voxel", "-1", "--out", s.path("m.ply")],
                       "batch 0": ["query", "--map", m, "--points", s.path("pts.txt"), "--out", s.path("q.csv"),
                                   "--batch", "0"],
                       "bad --set": ["--set", "novalue", "mesh", "--map", m, "--out", s.path("m.ply")]}.items():
        s.case("arguments", name, [*args])

    shutil.rmtree(work, ignore_errors=True)
    cats = {}
    for r in s.results:
        c = cats.setdefault(r["category"], {"cases": 0})
        c["cases"] += 1
        c[r["verdict"]] = c.get(r["verdict"], 0) + 1
    kinds = ["ok", "crash", "hang", "unbounded", "data lost", "silent", "bad error"]
    print("\n%-10s %6s " % ("category", "cases") + " ".join("%9s" % k for k in kinds))
    total = {k: 0 for k in kinds}
    for name, c in cats.items():
        print("%-10s %6d " % (name, c["cases"]) + " ".join("%9d" % c.get(k, 0) for k in kinds))
        for k in kinds:
            total[k] += c.get(k, 0)
    print("%-10s %6d " % ("total", len(s.results)) + " ".join("%9d" % total[k] for k in kinds))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"cases": s.results, "totals": total}, f, indent=1)
    sys.exit(0 if total["ok"] == len(s.results) else 1)


if __name__ == "__main__":
    main()
