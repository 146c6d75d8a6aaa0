# Particles alone (gas.model: none): 20,000 glass spheres of 2 mm, inserted at random in the lower 12 cm of
# the paper's pseudo-2-D box (0.21 m wide, 12 mm deep), fall and settle on its floor. No gas step, no
# coupling: the run costs the DEM only (docs/benchmarks.md, "A scene without gas"). The grid only splits
# the box between the ranks (and gives the snapshots their uniform gas fields).
title: "pour of 2 mm glass spheres, no gas"
gravity: [0, 0, -9.81]
domain: {size: [0.21, 0.012, 0.3]}
grid: {cells: [30, 1, 40], ranks: [0, 1, 1]}
gas: {model: none}
time: {end: 0.3, dt: 1.0e-4}
particles:
  groups:
    - {diameter: 0.002, density: 2526, insert: random, count: 20000, seed: 11,
       region: {min: [0, 0, 0], max: [0.21, 0.012, 0.12]}}
  contact: {k_n: 10000, e_n: 0.97, beta_0: 0.33, mu_f: 0.1}
  dt_fraction: 0.1
  skin: 0.0006
output:
  directory: out/pour_no_gas
  interval: 0.05
  progress_seconds: 30
