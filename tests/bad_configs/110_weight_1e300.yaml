# expect 2: objective.energy: must be within +-1e+06
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
objective: {energy: 1.0e+300}
