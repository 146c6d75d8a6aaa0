# a case with a misspelt key on line 6
domain: {size: [1, 1, 1]}
grid: {cells: [4, 4, 4]}
time: {end: 1}
gas:
  viscosty: {value: 1e-5}
