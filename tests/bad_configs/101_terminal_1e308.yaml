# expect 2: terminal.x: must be within +-1e+06
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 1.0e+308}
