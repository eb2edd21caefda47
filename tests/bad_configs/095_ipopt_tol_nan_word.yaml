# expect 2: collocation.ipopt: tol: must be a finite number, got nan
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
collocation: {ipopt: {tol: nan}}
