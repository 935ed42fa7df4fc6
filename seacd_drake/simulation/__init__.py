"""Build a simulator for a built diagram and run it: integrator choice, witness
isolation, wall-clock watchdog, the run's result."""
