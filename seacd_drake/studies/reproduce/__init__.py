"""The thesis' studies, reproduced from fresh runs (one module per chapter)."""
