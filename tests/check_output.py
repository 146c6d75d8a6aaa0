#!/usr/bin/env python3
"""Runs a tiny case on 2 ranks and checks that every HDF5 path the XDMF names exists with the shape the
XDMF declares, and that the monitors CSV has its columns. Usage: check_output.py CFDDEM WORKDIR"""
import os, subprocess, sys, xml.etree.ElementTree as ET
import h5py, numpy as np

exe, work = sys.argv[1], sys.argv[2]
os.makedirs(work, exist_ok=True)
case = os.path.join(work, "case.yaml")
with open(case, "w") as f:
    f.write("""domain: {size: [0.1, 0.02, 0.2]}
grid: {cells: [8, 2, 16]}
boundaries:
  z_min: {type: inlet, velocity: 0.1, temperature: 350}
  z_max: {type: outlet}
time: {end: 0.02, dt: 0.005}
output: {directory: %s/out, interval: 0.01}
""" % work)
mpirun = os.environ.get("MPIEXEC", "mpirun")
subprocess.run([mpirun, "-np", "2", "--oversubscribe", exe, case], check=True)
xdmf = os.path.join(work, "out", "fields.xdmf")
root = ET.parse(xdmf).getroot()
steps = root.findall(".//Grid[@GridType='Uniform']")
assert len(steps) == 3, f"expected 3 snapshots (t = 0, 0.01, 0.02), found {len(steps)}"
times = [float(g.find("Time").get("Value")) for g in steps]
assert np.allclose(times, [0, 0.01, 0.02]), times
n = 0
for g in steps:
    for item in g.findall(".//Attribute/DataItem"):
        fname, path = item.text.strip().split(":")
        dims = tuple(int(x) for x in item.get("Dimensions").split())
        with h5py.File(os.path.join(work, "out", fname), "r") as h:
            assert path in h, f"{fname} has no {path}"
            assert h[path].shape == dims, f"{fname}:{path} has shape {h[path].shape}, XDMF says {dims}"
            assert np.all(np.isfinite(h[path][...]))
            n += 1
with h5py.File(os.path.join(work, "out", "fields_000002.h5"), "r") as h:
    assert abs(h.attrs["time"] - 0.02) < 1e-12
    T = h["T"][...]
    assert T.max() > 300.0 and T.max() <= 350.0 + 1e-9, T.max()
header = open(os.path.join(work, "out", "monitors.csv")).readline().strip().split(",")
assert header[:5] == ["time_s", "step", "dt_s", "mass_kg", "energy_J"], header
print(f"output ok: {len(steps)} snapshots, {n} datasets match the XDMF")
