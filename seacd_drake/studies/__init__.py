"""Studies built from many runs: the thesis reproductions, bench, sweep, compare,
the offline optimum, worker pools."""
