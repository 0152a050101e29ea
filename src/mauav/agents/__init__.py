"""Learners: SAC (paper Algorithm 1) and the AC baseline, in JAX; pure functions, no file I/O.

The algorithms are found by name in :mod:`mauav.agents.registry`.
"""
