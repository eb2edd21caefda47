# expect 2: the limit is 4 GB
kind: optimize
model: {name: planar_exact}
horizon: {T: 9.0e+5}
terminal: {x: 0.5}
