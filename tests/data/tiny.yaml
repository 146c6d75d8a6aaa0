# a tiny case for the command-line tests: PETSc options from the case's petsc: section
domain: {size: [0.1, 0.1, 0.1]}
grid: {cells: [8, 8, 8]}
boundaries:
  z_min: {type: inlet, velocity: 0.1, temperature: 320}
  z_max: {type: outlet}
time: {end: 0.003, dt: 0.001}
output: {directory: out/tiny}
petsc:
  ksp_converged_reason: ""
