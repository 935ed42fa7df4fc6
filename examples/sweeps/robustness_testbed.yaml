# The robustness study: the test bed (thesis chapters 3-4) with its strategies
# under +-20 % arm inertia and spring rate, encoder noise, and a slower or
# faster, delayed caliper servo, 100 paired samples (every strategy meets the
# same 100 test beds). Each sample also draws the seed of the test bed's
# run-to-run variation and of the encoder noise.
#   seacd sweep examples/sweeps/robustness_testbed.yaml --plot results/robust_testbed.png
# With encoder noise the PID rattles the slack: about 2.5 s of CPU per 8 s run,
# 6.5 s with the MPC; some 10 min on 2 free cores (benchmarks/testbed_study.py).
description: +-20 % inertia and stiffness, encoder noise, servo lag; test bed
scenario: testbed
# locked (the stiff joint) is left out: the caliper clamped from the start
# has nothing to time, and its figures are in `seacd reproduce testbed`.
strategies: [passive, bang-bang, mpc]
# The MPC is designed for the nominal bench: its prediction keeps the
# calibrated arm and spring and the servo's data sheet (60° in 0.2 s, no dead
# time) while the sampled bench differs.
set:
  model_Jl: 0.1955
  model_k: 1.2
  servo_model: datasheet
random:
  count: 100
  seed: 2026
  fields:
    Jl: {scale: [0.8, 1.2]}                 # kg·m², around the calibrated arm
    k: {scale: [0.8, 1.2]}                  # N·m/rad, around the calibrated spring pair
    encoder_noise_deg: {range: [0.0, 0.5]}  # deg, std per 5 ms sample (0: quantization only)
    servo_travel_time: {range: [0.1, 0.3]}  # s for the rated travel (thesis servo: 0.2)
    servo_dead_time: {range: [0.0, 0.02]}   # s of command delay (whole 20 ms servo frames)
    seed: {integers: [0, 999999]}           # run-to-run variation and noise
