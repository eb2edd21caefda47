# expect 2: collocation.warm_up.tau_bounds.0: must be a finite number, got -inf
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
collocation: {warm_up: [{tau_bounds: [-inf, inf]}]}
