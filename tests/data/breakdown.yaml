# A hot jet with a fixed time step far above its CFL limit: the run must stop with a message naming the
# step, the place and the quantity, and leave the snapshots written before intact (tests/check_breakdown.py).
title: 'breakdown: a fixed time step 14 times the advective limit'
gravity:
- 0
- 0
- -9.81
domain:
  size:
  - 0.21
  - 0.015
  - 0.4
grid:
  cells:
  - 42
  - 1
  - 80
gas:
  model: compressible
  viscosity:
    model: sutherland
    value: 1.716e-05
    S: 110.4
  conductivity:
    model: sutherland
    value: 0.0241
    S: 194
initial:
  temperature: 300
boundaries:
  x_min:
    type: wall
    slip: no_slip
  x_max:
    type: wall
    slip: no_slip
  y_min:
    type: wall
    slip: free_slip
  y_max:
    type: wall
    slip: free_slip
  z_min:
    type: inlet
    velocity: 0.3
    temperature: 300
    patches:
    - min:           # the two 5 mm cells whose centres lay inside the 1.4 cm nozzle of hot_jet before
      - 0.1          # patch edges had to lie on cell faces
      - 0.0
      max:
      - 0.11
      - 0.015
      mass_flux: 17.55
      temperature: 700
      start: 0
      end: 0.18
  z_max:
    type: outlet
    pressure: 101325
    temperature: 300
time:
  end: 0.05
  dt: 0.002
output:
  directory: out/breakdown
  interval: 0.002
  progress_seconds: 1000000000.0
