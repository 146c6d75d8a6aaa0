# 10,000 glass spheres of 2 mm settling in the paper's pseudo-2-D box (0.21 m x 0.015 m), the bed that the
# bubble study starts from. The particles settle through still, isothermal air, two-way coupled (drag,
# pressure-gradient force; the gas is displaced by them).
title: settling bed, 10k glass spheres of 2 mm
domain: {size: [0.21, 0.015, 0.3]}
grid: {cells: [42, 3, 60]}
gas: {energy: false}
boundaries:
  z_max: {type: outlet}
time: {end: 0.4, dt_max: 1.0e-3}
particles:
  groups:
    - diameter: 0.002
      density: 2526
      insert: random
      region: {min: [0, 0, 0], max: [0.21, 0.015, 0.065]}
      count: 10000
      seed: 7
  contact: {k_n: 7000, e_n: 0.97, beta_0: 0.33, mu_f: 0.1}
  dt_fraction: 0.05
output: {directory: out/settling_bed, interval: 0.05}
