# expect 2: horizon.T: must be at least 0.001 s
kind: optimize
model: {name: planar_exact}
horizon: {T: 1.0e-300}
terminal: {x: 0.5}
