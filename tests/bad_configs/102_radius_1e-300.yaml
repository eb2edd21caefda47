# expect 2: model.params.Rs: must be at least 1e-06
kind: optimize
model: {name: planar_exact, params: {Rs: 1.0e-300}}
horizon: {T: 1}
terminal: {x: 0.5}
