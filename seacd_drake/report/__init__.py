"""Tables, figures, diagrams, animation and progress: what a person reads."""
