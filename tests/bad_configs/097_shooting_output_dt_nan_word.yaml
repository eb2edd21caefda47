# expect 2: shooting.output_dt: must be a finite number, got nan
kind: optimize
model: {name: planar_exact}
horizon: {T: 1}
terminal: {x: 0.5}
shooting: {output_dt: NaN}
