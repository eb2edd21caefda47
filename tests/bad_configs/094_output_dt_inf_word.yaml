# expect 2: output_dt: must be a finite number, got inf
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
output_dt: inf
