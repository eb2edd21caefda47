# expect 2: a path of zero length
kind: optimize
model: {name: full_3d}
horizon: {T: 2}
path: {type: polyline, points: [[1, 1], [1, 1], [1, 1]]}
