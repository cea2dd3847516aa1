timestep: 0.001
control_period: 0.02
task:
  kind: track
  steps:
    - {time: 0.5, q: [0, 0, 0, 0.5, 0]}
