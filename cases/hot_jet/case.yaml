# A hot jet into a pseudo-2-D box of air (no particles yet): the bubble study's nozzle, gas phase only.
title: hot jet into a pseudo-2-D box (gas only)
gravity: [0, 0, -9.81]
domain:
  size: [0.21, 0.015, 0.4]        # width, depth, height [m]
grid:
  cells: [30, 1, 80]              # 7 mm across (the nozzle is two cells), 5 mm up, one across the depth
gas:
  model: compressible
  viscosity: {model: sutherland, value: 1.716e-5, S: 110.4}
  conductivity: {model: sutherland, value: 0.0241, S: 194}
initial:
  temperature: 300
boundaries:
  x_min: {type: wall, slip: no_slip}
  x_max: {type: wall, slip: no_slip}
  y_min: {type: wall, slip: free_slip}
  y_max: {type: wall, slip: free_slip}
  z_min:
    type: inlet
    velocity: 0.3                 # background gas [m/s]
    temperature: 300
    patches:                      # the central nozzle, 1.4 cm wide, on for 0.18 s
      - {min: [0.098, 0.0], max: [0.112, 0.015], mass_flux: 17.55, temperature: 700, start: 0, end: 0.18}
  z_max: {type: outlet, pressure: 101325, temperature: 300}
time:
  end: 0.25
  cfl: 0.5
  dt_max: 1.0e-3
output:
  directory: out/hot_jet
  interval: 0.05
  profiles:
    - {field: T, axis: 2}
  pressure_drops:
    - {name: dp_bed, axis: 2, a: 0.01, b: 0.39}
