"""Learned parts trained on data autograsp labels itself in simulation: datasets, training
entry points (the models they train are loaded where they are used)."""
