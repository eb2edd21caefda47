# expect 2: torques.tau1.constant.value: must be within +-1e+06
kind: simulate
model: {name: full_3d}
final_time: 1
torques:
  tau1: {type: constant, value: 1.0e+308}
  tau2: {type: constant, value: 1}
