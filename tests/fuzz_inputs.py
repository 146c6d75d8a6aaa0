#!/usr/bin/python3
"""Fuzz cfddem's input handling with a fixed seed: random mutations of the case files in cases/ and
tests/data (keys, types, values, YAML syntax, truncation) and random corruptions of a particle file
(truncation, flipped bytes, datasets removed, resized or retyped) and of a checkpoint given to --restart
(any dataset of /gas, /particles or /run, the root attributes), each run through `cfddem --check`, which
sets the run up without stepping (some at 2 ranks).

Every run must end cleanly: exit 0 (the mutation left a valid input) or exit 1 with one "cfddem: error:" line
naming the file (and the key, line or dataset); never a signal, an abort (exit 2), a PETSc traceback or a
hang (20 s). Before the random part, each particle-file and checkpoint defect the docs list is checked for
its message.

  fuzz_inputs.py MPIEXEC CFDDEM SOURCE_DIR [--runs N] [--seed S]
"""
import argparse
import launch  # tests/launch.py: the MPI launcher CMake found
import concurrent.futures
import glob
import os
import random
import re
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("mpiexec")
ap.add_argument("cfddem")
ap.add_argument("source")
ap.add_argument("--runs", type=int, default=240)
ap.add_argument("--seed", type=int, default=20261216)
args = ap.parse_args()
rng = random.Random(args.seed)
t0 = time.time()

BED = """domain: {size: [0.04, 0.01, 0.06]}
grid: {cells: [8, 1, 12]}
boundaries:
  z_max: {type: outlet}
time: {end: 0.003, dt: 0.001}
output: {directory: bed, progress_seconds: 1e9}
particles:
  groups:
    - {diameter: 0.002, density: 2500, insert: lattice, region: {min: [0, 0, 0], max: [0.04, 0.01, 0.004]}}
  contact: {k_n: 1000}
"""
FROM = """domain: {size: [0.04, 0.01, 0.06]}
grid: {cells: [8, 1, 12]}
boundaries:
  z_max: {type: outlet}
time: {end: 0.01}
particles:
  file: %s
  contact: {k_n: 1000}
"""


# A singleton (cfddem started without mpirun) need not start Open MPI's run-time daemon: 0.3 s instead of 0.5.
ENV = dict(os.environ, OMPI_MCA_ess_singleton_isolated="1")


retries = 0


def run(argv, timeout=20):
    """Runs argv; an Open MPI start-up that failed before cfddem's own code ran (seen once in ~1000 runs
    with four singletons starting at once) is tried again, up to twice, and counted."""
    global retries
    for attempt in range(3):
        try:
            r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=ENV)
        except subprocess.TimeoutExpired:
            return "timeout", ""
        text = r.stdout + r.stderr
        if r.returncode == 0 or "An error occurred in MPI_Init" not in text or attempt == 2:
            return r.returncode, text
        retries += 1


def cfddem(case, ranks, restart=None):
    pre = launch.mpirun(ranks, args.mpiexec) if ranks > 1 else []
    return run(pre + [args.cfddem, "--check", case] + (["--restart", restart] if restart else []))


# A checkpoint (with contact history and temperatures) to corrupt.
shutil.rmtree("bed", ignore_errors=True)
with open("bed.yaml", "w") as f:
    f.write(BED)
code, text = run(launch.mpirun(2, args.mpiexec) + [args.cfddem, "bed.yaml"], timeout=120)
if code != 0:
    sys.exit("could not write the particle file to corrupt:\n" + text)
GOOD = "bed/checkpoint.h5"
with h5py.File(GOOD, "r") as f:
    if int(f["/particles"].attrs["contacts_total"][()]) <= 0:
        sys.exit("the checkpoint to corrupt has no contacts")

failures = []


def judge(what, code, text, must=None):
    """A clean end: 0, or 1 with a cfddem error naming the input; `must`: the message expected."""
    bad = None
    if code == "timeout":
        bad = "hung (20 s)"
    elif code not in (0, 1) if must is None else code != 1:
        bad = f"exit {code}"
    elif "PETSC ERROR" in text or "MPI_ABORT" in text or "Segmentation" in text:
        bad = "a PETSc traceback, an abort or a crash"
    elif code == 1 and not re.search(r"cfddem: error: \S+", text):
        bad = "no 'cfddem: error:' message"
    elif must and not re.search(must, text):
        bad = f"the message does not match /{must}/"
    if bad:
        failures.append(f"{what}: {bad}\n" + "\n".join("    | " + l for l in text.splitlines()[-12:]))
    return bad is None


# --- each particle-file defect of docs/output.md, with its message, at 2 ranks ---
def variant(name, change):
    path = f"defect_{name}.h5"
    shutil.copy(GOOD, path)
    with h5py.File(path, "a") as f:
        change(f["particles"])
    return path


def set_row(ds, row, value, col=None):
    a = ds[...]
    if col is None:
        a.reshape(a.shape[0], -1)[row, 0] = value
    else:
        a[row, col] = value
    ds[...] = a


def resize(g, name, rows):
    a = g[name][...]
    del g[name]
    g[name] = a[:rows]


defects = [
    ("missing", lambda g: g.__delitem__("velocity"), r"dataset /particles/velocity is missing"),
    ("shape", lambda g: resize(g, "omega", 150), r"dataset /particles/omega has shape \(150, 3\), expected \(200, 3\)"),
    ("nan", lambda g: set_row(g["position"], 7, np.nan, 2), r"dataset /particles/position, row 7: z = nan m is not finite"),
    ("diameter", lambda g: set_row(g["diameter"], 3, 0.0), r"dataset /particles/diameter, row 3: 0; diameter must be > 0"),
    ("duplicate", lambda g: set_row(g["id"], 4, g["id"][5]), r"dataset /particles/id: id \d+ occurs more than once"),
    ("mass", lambda g: set_row(g["mass"], 9, g["mass"][9] * 1e6), r"dataset /particles/mass, row 9: .* is a density of"),
    ("thermal", lambda g: g.__delitem__("temperature"), r"dataset /particles/temperature is missing \(the case solves the gas energy"),
    ("contacts", lambda g: resize(g, "contacts", 3), r"dataset /particles/contacts has shape \(3, 4\)"),
]
for name, change, message in defects:
    path = variant(name, change)
    case = f"defect_{name}.yaml"
    with open(case, "w") as f:
        f.write(FROM % path)
    code, text = cfddem(case, 2)
    ok = judge(f"particle file, {name}", code, text, must=re.escape(f"{case}: particles.file: '{path}': ") + message)
    print(f"{'ok  ' if ok else 'FAIL'} particle file with {name}: exit {code}")


# --- each checkpoint defect of docs/output.md, for --restart, at 2 ranks ---
def checkpoint_variant(name, change):
    path = f"restart_{name}.h5"
    shutil.copy(GOOD, path)
    with h5py.File(path, "a") as f:
        change(f)
    return path


def truncate(path, fraction):
    data = open(GOOD, "rb").read()
    open(path, "wb").write(data[:int(len(data) * fraction)])


def replace(f, name, a):
    del f[name]
    f[name] = a


checkpoint_defects = [
    ("gas missing", lambda f: f.__delitem__("gas/p"), r"dataset /gas/p is missing"),
    ("gas shape", lambda f: replace(f, "gas/T", f["gas/T"][:, :, :-1]),
     r"dataset /gas/T has shape \(12, 1, 7\) of 3 dimensions; this case's grid needs \(12, 1, 8\)"),
    ("gas nan", lambda f: replace(f, "gas/p", np.where(np.arange(f["gas/p"].size).reshape(f["gas/p"].shape) == 5,
                                                        np.nan, f["gas/p"][...])), r"dataset /gas/p holds nan"),
    ("version", lambda f: f.attrs.__setitem__("format_version", 2.0), r"checkpoint format version 2; this cfddem"),
    ("run entry", lambda f: f.__delitem__("run/run.time"), r"the checkpoint has no entry /run/run.time"),
    ("run group", lambda f: f.__delitem__("run"), r"group /run is missing"),
    ("particles", lambda f: f.__delitem__("particles/gas_force") if "particles/gas_force" in f else f.__delitem__("particles/velocity"),
     r"dataset /particles/\w+ is missing"),
]
for name, change, message in checkpoint_defects:
    path = checkpoint_variant(name.replace(" ", "_"), change)
    code, text = cfddem("bed.yaml", 2, path)
    ok = judge(f"checkpoint, {name}", code, text, must=re.escape(f"--restart: '{path}': ") + message)
    print(f"{'ok  ' if ok else 'FAIL'} checkpoint with {name}: exit {code}")
truncate("restart_truncated.h5", 0.5)
for name, path, message in [("truncated", "restart_truncated.h5", r"not an HDF5 file|cannot be opened as HDF5|cannot be read"),
                            ("snapshot", "bed/fields_000000.h5", r"holds particles only"),
                            ("case", "bed.yaml", r"not an HDF5 file")]:
    code, text = cfddem("bed.yaml", 2, path)
    ok = judge(f"checkpoint, {name}", code, text, must=re.escape(f"--restart: '{path}': ") + message)
    print(f"{'ok  ' if ok else 'FAIL'} checkpoint that is a {name} file: exit {code}")
with open("bed_changed.yaml", "w") as f:
    f.write(BED.replace("k_n: 1000", "k_n: 2000"))
code, text = cfddem("bed_changed.yaml", 2, GOOD)
ok = judge("checkpoint of another case", code, text, must=r"particles\.contact\.k_n: 1000 in the checkpoint, 2000 in bed_changed\.yaml")
print(f"{'ok  ' if ok else 'FAIL'} restart with a changed contact law: exit {code}")


def corrupt_checkpoint(path):
    """A random corruption anywhere in a checkpoint: bytes, a dataset of any group, an attribute."""
    if rng.random() < 0.3:
        return corrupt_file(path)
    shutil.copy(GOOD, path)
    with h5py.File(path, "a") as f:
        names = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        name = rng.choice(names)
        kind = rng.choice(["remove", "resize", "retype", "nan", "root attribute"])
        if kind == "remove":
            del f[name]
        elif kind == "resize":
            a = f[name][()]
            a = np.atleast_1d(a) if not isinstance(a, bytes) else np.array([1.0])
            replace(f, name, np.concatenate([a, a[:1]]) if rng.random() < 0.5 else a[:max(0, a.shape[0] - 1)])
        elif kind == "retype":
            a = f[name][()]
            replace(f, name, np.array(a).astype(np.int32) if not isinstance(a, bytes) and rng.random() < 0.5 else b"x")
        elif kind == "nan":
            a = f[name][()]
            if isinstance(a, bytes):
                replace(f, name, b"garbage: [")
            else:
                a = np.array(a, dtype=float)
                a.reshape(-1)[rng.randrange(a.size)] = rng.choice([np.nan, np.inf, -1e300])
                replace(f, name, a)
        else:
            attr = rng.choice(["format", "format_version", "time", "step"])
            f.attrs[attr] = rng.choice([b"cfddem checkpoint", b"x", -1.0, 1.0, 2.0, float("nan")])
            name = attr
    return f"{kind} {name}"


# --- random mutations ---
SOURCES = [os.path.join(args.source, p) for p in
           ["cases/hot_jet/case.yaml", "cases/settling_bed/case.yaml", "cases/minimum_fluidization/case.yaml",
            "cases/packed_bed_heating/case.yaml", "tests/data/tiny.yaml", "cases/bubble/bed_3mm_quick.yaml"]]
texts = {os.path.basename(os.path.dirname(p)) + "_" + os.path.basename(p): open(p).read() for p in SOURCES}
texts["from_file.yaml"] = FROM % GOOD
VALUES = ["-1", "0", "1e30", "-1e30", ".nan", ".inf", "abc", "[1, 2]", "[1, 2, 3, 4]", "{a: 1}", "true", "''",
          "1e-30", "3", "0.5", "2", "-0.5", "[0, 0, 0]", "null", "1e6"]
JUNK = [":", "[", "]", "{", "}", "- ", "\t", "&a ", "*b ", "'", '"', "%", "@", "\n  ", ": :"]
SCALAR = re.compile(r"(?<=[:\[,{]\s)[^\s,\[\]{}#][^,\[\]{}#\n]*")


def mutate_text(text):
    lines = text.split("\n")
    kind = rng.choice(["delete", "duplicate", "value", "value", "value", "key", "junk", "truncate", "swap", "indent"])
    i = rng.randrange(len(lines))
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "value":
        spots = [(k, m) for k, l in enumerate(lines) for m in SCALAR.finditer(l)]
        if spots:
            k, m = rng.choice(spots)
            lines[k] = lines[k][:m.start()] + rng.choice(VALUES) + lines[k][m.end():]
    elif kind == "key":
        keys = [(k, m) for k, l in enumerate(lines) for m in re.finditer(r"[A-Za-z_]+(?=:)", l)]
        if keys:
            k, m = rng.choice(keys)
            w = m.group(0)
            j = rng.randrange(len(w))
            lines[k] = lines[k][:m.start()] + w[:j] + rng.choice("xq_") + w[j + 1:] + lines[k][m.end():]
    elif kind == "junk":
        l = lines[i]
        j = rng.randrange(len(l) + 1)
        lines[i] = l[:j] + rng.choice(JUNK) + l[j:]
    elif kind == "truncate":
        t = "\n".join(lines)
        return kind, t[:rng.randrange(len(t))]
    elif kind == "swap":
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "indent":
        lines[i] = rng.choice(["", " ", "    "]) + lines[i].lstrip()
    return kind, "\n".join(lines)


def corrupt_file(path):
    kind = rng.choice(["truncate", "flip", "remove", "resize", "retype", "attribute"])
    if kind in ("truncate", "flip"):
        data = bytearray(open(GOOD, "rb").read())
        if kind == "truncate":
            data = data[:rng.randrange(len(data))]
        else:
            for _ in range(rng.randint(1, 20)):
                data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        open(path, "wb").write(bytes(data))
        return kind
    shutil.copy(GOOD, path)
    with h5py.File(path, "a") as f:
        g = f["particles"]
        names = sorted(g.keys())
        name = rng.choice(names)
        if kind == "remove":
            del g[name]
        elif kind == "resize":
            a = g[name][...]
            del g[name]
            g[name] = np.concatenate([a, a[:rng.randint(1, 5)]]) if rng.random() < 0.5 else a[:rng.randrange(a.shape[0])]
        elif kind == "retype":
            a = g[name][...]
            del g[name]
            g[name] = a.astype(np.int32) if rng.random() < 0.5 else np.array([b"x"] * a.shape[0])
        else:
            attr = rng.choice(["count", "has_contacts", "contacts_total"])
            g.attrs[attr] = rng.choice([-1.0, 0.0, 1e20, float("nan"), 3.5, 7.0])
    return kind + " " + name if kind != "attribute" else kind + " " + attr


jobs = []
for k in range(args.runs):
    ranks = 2 if k % 8 == 0 else 1
    restart = None
    if k % 8 == 3:
        path = f"fuzz_{k}.h5"
        kind = "particle file: " + corrupt_file(path)
        case = f"fuzz_{k}.yaml"
        with open(case, "w") as f:
            f.write(FROM % path)
    elif k % 8 == 7:
        restart = f"fuzz_{k}.h5"
        kind = "checkpoint: " + corrupt_checkpoint(restart)
        case = "bed.yaml"
    else:
        src = rng.choice(sorted(texts))
        kind, text = mutate_text(texts[src])
        kind = f"{src}: {kind}"
        case = f"fuzz_{k}.yaml"
        with open(case, "w") as f:
            f.write(text)
    jobs.append((k, kind, case, ranks, restart))

outcomes = {0: 0, 1: 0}
with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
    for (k, kind, case, ranks, _), (code, text) in zip(jobs, pool.map(lambda j: cfddem(j[2], j[3], j[4]), jobs)):
        if judge(f"run {k} ({kind}, {ranks} rank{'s' if ranks > 1 else ''}, {case})", code, text):
            outcomes[code] += 1
            if code == 1 and case not in text and not re.search(r"fuzz_\d+\.h5", text):
                failures.append(f"run {k} ({kind}): the message does not name {case} or the file:\n    | " + text.strip()[-400:])
print(f"{len(jobs)} mutated inputs in {time.time() - t0:.1f} s: {outcomes[1]} stopped with a message, "
      f"{outcomes[0]} still valid, {len(failures)} failures; {retries} Open MPI start-ups tried again")
for f in failures:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
