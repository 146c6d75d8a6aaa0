#!/usr/bin/env python3
"""Draws the gas temperature with velocity vectors for each snapshot of a run (a vertical x-z slice at the
middle of the depth), and the monitors. Usage: plot_snapshot.py OUTDIR  (uses Debian's /usr/bin/python3)"""
import csv, glob, os, sys
import h5py, numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import xml.etree.ElementTree as ET

out = sys.argv[1]
root = ET.parse(os.path.join(out, "fields.xdmf")).getroot()
geo = root.find(".//Geometry")
items = geo.findall("DataItem")
oz, oy, ox = (float(v) for v in items[0].text.split())
dz, dy, dx = (float(v) for v in items[1].text.split())
files = sorted(glob.glob(os.path.join(out, "fields_*.h5")))
for path in files:
    with h5py.File(path, "r") as h:
        t = float(h.attrs["time"])
        field = "T" if "T" in h else "p"
        f = h[field][...]
        v = h["velocity"][...]
    nz, ny, nx = f.shape
    j = ny // 2
    x = ox + (np.arange(nx) + 0.5) * dx
    z = oz + (np.arange(nz) + 0.5) * dz
    fig, ax = plt.subplots(figsize=(4, 6))
    im = ax.pcolormesh(ox + np.arange(nx + 1) * dx, oz + np.arange(nz + 1) * dz, f[:, j, :], cmap="inferno", shading="flat")
    step = max(1, nx // 20)
    ax.quiver(x[::step], z[::step], v[::step, j, ::step, 0], v[::step, j, ::step, 2], color="c", scale=None, width=0.004)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]"); ax.set_ylabel("z [m]")
    ax.set_title(f"{field} and gas velocity, t = {t:.3f} s")
    fig.colorbar(im, ax=ax, label=f"{field} [K]" if field == "T" else f"{field} [Pa]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "snapshot_" + os.path.basename(path)[7:13] + ".png"), dpi=110)
    plt.close(fig)
rows = list(csv.DictReader(open(os.path.join(out, "monitors.csv"))))
if rows:
    cols = [c for c in rows[0] if c not in ("time_s", "step", "dt_s")]
    t = np.array([float(r["time_s"]) for r in rows])
    fig, axs = plt.subplots(len(cols), 1, figsize=(6, 2.2 * len(cols)), sharex=True)
    for a, c in zip(np.atleast_1d(axs), cols):
        a.plot(t, [float(r[c]) for r in rows])
        a.set_ylabel(c)
    np.atleast_1d(axs)[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "monitors.png"), dpi=110)
print(f"drew {len(files)} snapshots and the monitors in {out}")
