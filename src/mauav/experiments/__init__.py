"""Experiments: the main job, the paper's figures and sweeps. They write data; plotting only reads it."""
