# Reference rates for `navtuner reproduce --plan`, used only where this machine
# has measured nothing yet (every finished unit of a study records its own rate
# in <study>/reproduce.json, and those win). Seconds per unit, measured on a
# 2-core machine:
#   collect@T, greedy@T, evaluate:WORLD@T: worker-seconds per episode (time limit T s)
#   dqn:SPACE@T: seconds per training rollout (2 actors)
#   supervised:ARCH: seconds per (epoch x collection episode) of samples
#   report: seconds per report
rates:
  collect@600: 0.44
  collect@20: 0.3
  greedy@600: 1.0
  greedy@30: 0.5
  dqn:2d@600: 0.8
  dqn:7d@600: 0.8
  dqn:2d@30: 0.5
  dqn:7d@30: 0.5
  supervised:linear: 0.0005
  supervised:mlp: 0.001
  supervised:cnn: 0.005
  evaluate:maze@300: 1.0
  evaluate:campus@300: 1.0
  evaluate:sector@300: 1.0
  evaluate:office@300: 1.0
  evaluate:maze@40: 0.5
  evaluate:campus@40: 0.5
  evaluate:sector@40: 0.5
  evaluate:office@40: 0.5
  report: 60
