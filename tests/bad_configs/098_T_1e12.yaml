# expect 2: horizon.T: must be within +-1e+06
kind: optimize
model: {name: planar_exact}
horizon: {T: 1e12}
terminal: {x: 0.5}
