"""The hyperparameters of the actor-critic (AC) (``ACConfig``), without JAX: a bad ``--set ac.*`` value is refused
before the numeric stack loads; ``mauav.agents.ac`` holds the algorithm itself."""

import dataclasses

from mauav.config import ConfigError
from mauav.hyperparameters import check_hyperparameters, integer, number, widths


@dataclasses.dataclass(frozen=True)
class ACConfig:
    """Actor-critic hyperparameters (see docs/agents.md)."""

    total_steps: int = 5_000_000
    """Environment steps per seed, summed over the parallel environments."""
    num_envs: int = 16
    """Parallel environments."""
    n_steps: int = 5
    """Rollout length per update (n of the n-step return)."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden widths of the policy and the value networks."""
    gamma: float = 0.99
    """Discount factor (paper Table I)."""
    learning_rate: float = 3e-4
    """Adam learning rate (policy and value)."""
    value_coef: float = 0.5
    """Weight c_V of the value loss."""
    entropy_coef: float = 0.0
    """Weight c_H of a fixed entropy bonus (0: plain actor-critic)."""
    max_grad_norm: float = 0.5
    """Global gradient-norm clip."""
    init_log_std: float = -0.5
    """Initial log standard deviation of the Gaussian policy."""
    reward_scale: float = 0.01
    """Rewards are multiplied by this for learning."""

    def __post_init__(self) -> None:
        check_hyperparameters(
            self,
            "ac",
            {
                "total_steps": integer(1),
                "num_envs": integer(1, 4096),
                "n_steps": integer(1, 10_000),
                "hidden": widths(),
                "gamma": number(0, 1),
                "learning_rate": number(0, 1, low_open=True),
                "value_coef": number(0, 1e3),
                "entropy_coef": number(0, 1e3),
                "max_grad_norm": number(0, 1e6, low_open=True),
                "init_log_std": number(-20, 5),
                "reward_scale": number(0, 1e3, low_open=True),
            },
        )
        per = self.num_envs * self.n_steps
        if self.total_steps % per:
            raise ConfigError(
                f"ac.total_steps = {self.total_steps} is invalid: allowed is a multiple of "
                f"num_envs x n_steps = {per}"
            )

    @property
    def steps_per_iteration(self) -> int:
        """Environment steps (all parallel envs) of one rollout."""
        return self.num_envs * self.n_steps
