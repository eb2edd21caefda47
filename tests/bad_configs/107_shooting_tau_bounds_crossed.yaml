# expect 2: shooting.tau_bounds: must be (lo, hi) with lo < hi
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
shooting: {tau_bounds: [2, -2]}
