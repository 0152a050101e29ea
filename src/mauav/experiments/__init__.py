"""Experiments: the main job and the paper's experiments (their jobs, setups and reports), built on
``mauav.runs`` and ``mauav.reports``."""
