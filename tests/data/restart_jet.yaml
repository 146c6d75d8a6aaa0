# Restart tests: a hot nozzle jet into a bed of 1 mm glass spheres falling onto the distributor.
title: restart test, hot jet into a bed
gravity: [0, 0, -9.81]
domain: {size: [0.06, 0.006, 0.09]}
grid: {cells: [12, 1, 18]}
gas:
  viscosity: {model: sutherland, value: 1.716e-5, S: 110.4}
  conductivity: {model: sutherland, value: 0.0241, S: 194}
initial: {temperature: 300, velocity: [0, 0, 0.6]}
boundaries:
  x_min: {type: wall, slip: no_slip}
  x_max: {type: wall, slip: no_slip}
  y_min: {type: wall, slip: free_slip}
  y_max: {type: wall, slip: free_slip}
  z_min:
    type: inlet
    velocity: 0.6
    temperature: 300
    patches:
      - {min: [0.025, 0], max: [0.035, 0.006], mass_flux: 8, temperature: 700, start: 0.002, end: 0.03}
  z_max: {type: outlet, pressure: 101325, temperature: 300}
time: {end: 0.02, cfl: 0.5, dt_max: 1.0e-4}
particles:
  groups:
    - {diameter: 0.001, density: 2526, heat_capacity: 840, temperature: 300, insert: random,
       region: {min: [0, 0, 0.005], max: [0.06, 0.006, 0.02]}, solids_fraction: 0.25, seed: 4}
  contact: {k_n: 2000, e_n: 0.97, beta_0: 0.33, mu_f: 0.1}
coupling: {drag: gidaspow, heat: gunn}
output:
  directory: out/restart_jet
  interval: 0.005
  monitor_interval: 0.0005
  progress_seconds: 1e9
  profiles:
    - {field: T, axis: 2}
  pressure_drops:
    - {name: dp, axis: 2, a: 0.005, b: 0.08}
  bubbles: {interval: 0.002}
