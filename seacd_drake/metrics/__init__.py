"""Metrics of a finished run: continuous-trace metrics, the test bed's sampled
metrics, impact metrics."""
