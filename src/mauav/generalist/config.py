"""The generalist's hyperparameters (``mauav train-generalist --set generalist.NAME=V``), validated."""

import dataclasses

from mauav.config import ConfigError
from mauav.generalist.gradients import OFFSET_GRADIENTS, OffsetGradient, offset_gradient
from mauav.generalist.sizes import PAD, NetConfig
from mauav.hyperparameters import check_hyperparameters, choice, flag, integer, number, positive

MA_POINTINGS = ("chosen", "least-turning")
"""The MA's start at each hover point of a rollout (``GeneralistConfig.ma_pointing``)."""


@dataclasses.dataclass(frozen=True)
class GeneralistConfig:
    """Hyperparameters of the generalist (``mauav train-generalist --set generalist.NAME=V``)."""

    iterations: int = 20_000
    """Gradient steps."""
    layouts_per_batch: int = 32
    """B: random layouts per gradient step."""
    samples: int = 16
    """N: rollouts sampled per layout; their mean is the shared baseline."""
    multistart: bool = False
    """POMO's multi-start (Kwon et al. 2020): each layout's rollouts instead start from distinct first BDs,
    one per padded slot (padded K rollouts; a padding slot's rollout chooses its first BD freely).
    Measured and not kept (fine-tuning the MA with it made its validation mission worse, docs/generalist.md);
    it stays so that the measurement can be repeated, and multi-start at inference
    (``decode_batch(starts=True)``, the benchmark's ``--starts``) uses the same forced first BD."""
    learning_rate: float = 2e-4
    """Adam step size."""
    max_grad_norm: float = 1.0
    """Gradients are clipped to this global norm."""
    k_min: int = 10
    """Fewest BDs of a training layout."""
    k_max: int = 50
    """Most BDs of a training layout."""
    k_bucket: int = PAD
    """Layouts are padded to a multiple of this many BDs (one compiled shape per multiple)."""
    side_min_m: float = 100.0
    """Smallest training square side L [m]."""
    side_max_m: float = 300.0
    """Largest training square side L [m]."""
    radius_share: float = 0.99
    """s: the hover point lies within s r_j of BD j (r_j its readable radius)."""
    offset_gradient: str = "score"
    """How the hover offset z learns: ``score`` (REINFORCE, its Gaussian log-probability in the loss) or
    ``pathwise`` (z = mu + sigma eps, the env's mission time differentiated through the hover points, the
    MA's turning through :func:`turning_slope`; the pointer stays REINFORCE) or ``mixed`` (both:
    ``score_share`` of the score estimate, which sees the reads a move gains or loses and the MA's turning,
    and the rest pathwise). The state enters the network detached either way."""
    score_share: float = 0.5
    """With ``mixed``: the weight of the score estimate of the offset's gradient (the pathwise one gets 1 - it);
    both estimate the same gradient, so the sum keeps its scale."""
    turning_slope: bool = True
    """With ``pathwise`` or ``mixed`` and the MA: add the slope of the MA's turning (:func:`turning_slope`) to the mission
    time's gradient (false: the flight's and reading's slope alone, as the MA's second shipped network was
    fine-tuned)."""
    ma_pointing: str = "chosen"
    """Where the MA starts at each hover point in training: ``chosen`` (at the chosen BD, served first with
    no turn) or ``least-turning`` (at the BD read there whose start gives the least turning time: the rule
    every plan flies; each step then tries each BD as the start). Measured and not kept (``least-turning``
    changed the validation mission by 0.01%); it stays so that the measurement can be repeated."""
    eval_every: int = 100
    """Gradient steps between greedy evaluations on the fixed validation layouts."""
    eval_layouts: int = 64
    """Validation layouts (K = 20, L = 200 m, start at the origin; drawn from a seed no test uses)."""
    checkpoint_every_s: float = 120.0
    """Wall time [s] between checkpoints."""
    embed_dim: int = NetConfig.embed_dim
    """d: width of the BD embeddings (the default is ``NetConfig``'s, its one definition)."""
    heads: int = NetConfig.heads
    """Attention heads of the encoder and the glimpse."""
    layers: int = NetConfig.layers
    """Encoder layers."""
    ff_dim: int = NetConfig.ff_dim
    """Hidden width of each encoder layer's feed-forward part."""

    def __post_init__(self) -> None:
        self.validate()  # a config that exists is a valid one, as the agents' configs are

    def gradient(self) -> OffsetGradient:
        """The offset's gradient estimator these hyperparameters name (``gradients.py``)."""
        return offset_gradient(self.offset_gradient, self.score_share)

    def net(self) -> NetConfig:
        return NetConfig(embed_dim=self.embed_dim, heads=self.heads, layers=self.layers, ff_dim=self.ff_dim)

    def validate(self) -> "GeneralistConfig":
        """Self, checked field by field (:mod:`mauav.hyperparameters`' rules) and across fields."""
        check_hyperparameters(self, "generalist", _RULES)
        if self.score_share != GeneralistConfig.score_share and self.offset_gradient != "mixed":
            raise ConfigError(
                f"generalist.score_share = {self.score_share!r} has no effect with offset_gradient = "
                f"{self.offset_gradient!r}: set generalist.offset_gradient=mixed"
            )
        for low, high in (("k_min", "k_max"), ("side_min_m", "side_max_m")):
            if getattr(self, low) > getattr(self, high):
                raise ConfigError(
                    f"generalist.{low} = {getattr(self, low)} is invalid: allowed is <= {high} = {getattr(self, high)}"
                )
        if self.embed_dim % self.heads:
            raise ConfigError(
                f"generalist.embed_dim = {self.embed_dim} is invalid: allowed is a multiple of heads = {self.heads}"
            )
        return self


_RULES = {
    **{
        name: integer(1)
        for name in (
            "iterations",
            "layouts_per_batch",
            "k_min",
            "k_max",
            "k_bucket",
            "eval_every",
            "eval_layouts",
            "embed_dim",
            "heads",
            "layers",
            "ff_dim",
        )
    },
    "samples": (integer(2)[0], "an integer >= 2 (the shared baseline needs >= 2)"),
    "multistart": flag(),
    "turning_slope": flag(),
    "score_share": number(0.0, 1.0, low_open=True, high_open=True),
    "offset_gradient": choice(*OFFSET_GRADIENTS),
    "ma_pointing": choice(*MA_POINTINGS),
    "radius_share": number(0.0, 1.0, low_open=True, high_open=True),
    **{
        name: positive()
        for name in ("learning_rate", "max_grad_norm", "side_min_m", "side_max_m", "checkpoint_every_s")
    },
}
"""Each field's rule (every field has one)."""
