"""Hyperparameter YAMLs, one file per algorithm, keyed by env id (read with ``importlib.resources``)."""
