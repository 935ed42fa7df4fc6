"""Analysis of the models: linearization, modes, frequency responses and the
closed forms of the linear cases."""
