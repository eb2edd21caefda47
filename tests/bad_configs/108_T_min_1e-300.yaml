# expect 2: horizon.T_min: must be at least 0.001 s
kind: optimize
model: {name: planar_exact}
horizon: {free: true, T_min: 1.0e-300, T_max: 2}
terminal: {x: 0.5}
