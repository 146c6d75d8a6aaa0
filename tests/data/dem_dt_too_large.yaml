# particles.dt above a third of the collision time must stop the run with a message
domain: {size: [0.02, 0.02, 0.04]}
grid: {cells: [2, 2, 6]}
gas: {energy: false}
time: {end: 0.001}
particles:
  groups:
    - {diameter: 0.002, density: 2526, insert: lattice, region: {min: [0, 0, 0], max: [0.02, 0.02, 0.01]}}
  contact: {k_n: 7000}
  dt: 5.0e-5
output: {directory: out/dem_dt_too_large}
