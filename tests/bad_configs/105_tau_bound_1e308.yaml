# expect 2: bounds.tau.1: must be within +-1e+06
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
bounds: {tau: [-1, 1.0e+308]}
