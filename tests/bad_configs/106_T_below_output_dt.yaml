# expect 2: shorter than output_dt
kind: optimize
model: {name: planar_exact}
horizon: {T: 0.01}
terminal: {x: 0.5}
