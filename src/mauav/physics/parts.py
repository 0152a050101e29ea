"""Names of a mission's parts, shared by the physics, the env and every report (no JAX here)."""

ENERGY_PARTS = ("flight", "hover", "comm", "ma")
"""The energy parts, in the order of every [4] energy array (the env state, trajectories, summaries):
the order of :class:`mauav.physics.energy.MissionEnergy`'s fields."""

ENERGY_LABELS = {"flight": "flight", "hover": "hover", "comm": "communication", "ma": "MA"}
"""How reports name each energy part."""
