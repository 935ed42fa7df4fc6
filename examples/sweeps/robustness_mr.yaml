# The MR scenario (thesis chapter 5) under +-20 % inertia and stiffness and an
# unmodelled coil lag of 0 to 20 ms (the damper's actuator lag), 100 samples.
description: +-20 % inertia and stiffness, 0-20 ms MR field lag
scenario: mr
strategies: all
# duration: the scenario's 20 s, so the passive SEA's ringing is measured too
random:
  count: 100
  seed: 2026
  fields:
    Jl: {scale: [0.8, 1.2]}          # kg·m², around 1
    k: {scale: [0.8, 1.2]}           # N·m/rad, around 2
    field_lag: {range: [0.0, 0.02]}  # s, first-order lag of the yield stress
