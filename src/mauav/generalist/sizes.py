"""The generalist's sizes, defined once and light to import (no JAX, no flax): the network's widths
(``NetConfig``) and the padding of layouts (``PAD``), so that its hyperparameters can be parsed and
refused before the numeric stack loads."""

import dataclasses

PAD = 10
"""Layouts are padded to a multiple of this many BDs (planning and, by default, training)."""


@dataclasses.dataclass(frozen=True)
class NetConfig:
    """Network sizes (the weights file records them; a file of other sizes does not load)."""

    embed_dim: int = 128  # d: width of the BD embeddings
    heads: int = 8  # attention heads (encoder and glimpse)
    layers: int = 3  # encoder layers
    ff_dim: int = 512  # hidden width of each encoder feed-forward part
    dynamic_hidden: int = 32  # hidden width of the per-step BD features' score biases
    logit_clip: float = 10.0  # C of the pointer's C tanh(score / C)
    init_log_std: float = -1.0  # initial log standard deviation of the hover offset's Gaussian

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)
