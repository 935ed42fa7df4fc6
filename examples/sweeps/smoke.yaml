# Two tiny runs: checks an installation or a Dask cluster in a few seconds.
#   seacd sweep examples/sweeps/smoke.yaml --scheduler local
scenario: ideal
strategies: [bang-bang]
set: {duration: 1.6, metrics_window: 0.5}
grid:
  b_high: [20, 100]
