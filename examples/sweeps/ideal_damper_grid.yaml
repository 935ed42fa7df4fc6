# Damper strength and hold window on the ideal scenario (thesis chapter 2):
# 5 x 3 grid points, 3 strategies = 45 runs.
description: control 1 and control 2 against the damper strength and window
scenario: ideal
strategies: [passive, bang-bang, trajectory-aware]
set:
  duration: 8.0          # s; enough for the 4 s metrics window and ringing
grid:
  b_high: [10, 20, 50, 100, 200]    # N·m·s/rad added to b0 when damping
  hold_window: [0.2, 0.4, 0.8]      # s after each zero crossing
