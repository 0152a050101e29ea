"""The generalist: one attention policy that plans any layout (docs/generalist.md).

``network.py`` is the encoder and pointer decoder; ``policy.py`` flies it in the
env, trains it by REINFORCE on random layouts and plans batches of layouts. It
sits beside the agents and planners: like a planner it acts on the env's state
(it needs the layout and the readable discs), like an agent it learns, never
from a planner.
"""
