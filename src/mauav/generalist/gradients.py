"""How training differentiates the hover offset z, as named estimators (``GeneralistConfig.offset_gradient``;
after rl4co's ``reinforce/baselines.py``, small objects chosen by name, not flags).

- :class:`ScoreGradient` (``score``): REINFORCE; the offset's Gaussian log-probability enters the loss
  and z is detached;
- :class:`PathwiseGradient` (``pathwise``): z = mu + sigma eps is reparameterised and the env's mission
  time is differentiated through the hover points (the pointer stays REINFORCE);
- :class:`MixedGradient` (``mixed``): both, ``score_share`` of the score estimate and the rest pathwise;
  both estimate the same gradient, so the sum keeps its scale.
The MA's turning slope (``GeneralistConfig.turning_slope``) belongs to the model
(``model.Generalist``), which flies the rollout.
"""

import dataclasses


@dataclasses.dataclass(frozen=True)
class OffsetGradient:
    """An estimator of the offset's gradient (static and hashable: one compiled training step each)."""

    name: str
    pathwise: bool
    """True: the mission time carries its gradient through the hover points."""
    score_share: float
    """The weight of the score (REINFORCE) estimate of the offset's gradient."""


def ScoreGradient() -> OffsetGradient:
    return OffsetGradient("score", pathwise=False, score_share=1.0)


def PathwiseGradient() -> OffsetGradient:
    return OffsetGradient("pathwise", pathwise=True, score_share=0.0)


def MixedGradient(score_share: float = 0.5) -> OffsetGradient:
    if not 0.0 < score_share < 1.0:
        raise ValueError(f"score_share = {score_share!r} is invalid: allowed is a number in (0, 1)")
    return OffsetGradient("mixed", pathwise=True, score_share=float(score_share))


OFFSET_GRADIENTS = ("score", "pathwise", "mixed")
"""The estimators' names."""


def offset_gradient(name: str, score_share: float = 0.5) -> OffsetGradient:
    """The estimator ``name`` (``score``, ``pathwise`` or ``mixed``; ``score_share`` is the mixed one's)."""
    if name == "score":
        return ScoreGradient()
    if name == "pathwise":
        return PathwiseGradient()
    if name == "mixed":
        return MixedGradient(score_share)
    raise ValueError(
        f"offset_gradient = {name!r} is invalid: allowed is one of {', '.join(OFFSET_GRADIENTS)}"
    )
