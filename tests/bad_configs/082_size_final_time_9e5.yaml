# expect 2: the limit is 4 GB
kind: simulate
model: {name: full_3d}
final_time: 9.0e+5
torques:
  tau1: {type: constant, value: 1}
  tau2: {type: constant, value: 1}
