# expect 2: ga.eq_tol: must be a finite number, got inf
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
solver: ga
ga: {eq_tol: inf}
