"""The generalist: one attention policy that plans any layout (docs/generalist.md), one module per job.

- ``config.py``: its hyperparameters, validated;
- ``instances.py``: layouts padded to a few shapes, random training layouts, flown episodes;
- ``symmetries.py`` and ``features.py``: the 8 symmetries of the square, what the network sees;
- ``network.py``: the encoder and pointer decoder (flax);
- ``model.py``: the network with its env, flying one episode;
- ``decoding.py``: decoding strategies by name (greedy, sampling) and batched best of N;
- ``gradients.py``: the hover offset's gradient estimators by name (score, pathwise, mixed);
- ``training.py``: the REINFORCE step with POMO's shared baseline;
- ``weights.py``: weights files, the shipped ones and a per-process cache;
- ``planning.py``: planning batches of layouts, the placement and nudge post-steps;
- ``planner.py``: the policy as a registered planning method (``mauav.planning``).

It sits above the planners (its post-steps use the placement and the refinement) and below the run
machinery (``runs/generalist.py`` trains it on disk). Like a planner it acts on the env's state (it needs
the layout and the readable discs); like an agent it learns, never from a planner.
"""
