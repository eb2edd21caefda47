# expect 2: path.radius: must be within +-1e+06
kind: optimize
model: {name: full_3d}
horizon: {T: 1}
path: {type: circle, center: [0, 1], radius: 1.0e+308}
