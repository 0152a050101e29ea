"""The hyperparameters of SAC (``SACConfig``), without JAX: a bad ``--set sac.*`` value is refused
before the numeric stack loads; ``mauav.agents.sac`` holds the algorithm itself."""

import dataclasses
from typing import Any, ClassVar

from mauav.config import ConfigError
from mauav.hyperparameters import check_hyperparameters, choice, integer, number, widths


@dataclasses.dataclass(frozen=True)
class SACConfig:
    """SAC hyperparameters (defaults chosen by measurement, see docs/agents.md)."""

    total_steps: int = 250_000
    """Environment steps per seed, summed over the parallel environments."""
    num_envs: int = 4
    """Parallel environments stepped together each iteration."""
    updates_per_step: float = 0.25
    """Gradient updates per environment step (update-to-data ratio)."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the actor and of each critic."""
    gamma: float = 0.99
    """Discount factor (paper Table I)."""
    tau: float = 0.005
    """Polyak coefficient of the target critics."""
    actor_lr: float = 3e-4
    """Adam learning rate of the actor."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critics."""
    alpha_lr: float = 3e-4
    """Adam learning rate of the temperature."""
    init_alpha: float = 0.1
    """Initial entropy coefficient alpha."""
    target_entropy: float | None = None
    """H_target; None means -target_entropy_scale dim(A) (paper Sec. III-C: -dim(A))."""
    target_entropy_scale: float = 1.0
    """H_target = -target_entropy_scale dim(A) when target_entropy is None (1: the paper's)."""
    batch_size: int = 256
    """Minibatch size of each update."""
    buffer_size: int = 100_000
    """Replay capacity [transitions]; a multiple of num_envs."""
    learning_starts: int = 5_000
    """Environment steps of uniform random actions before updates begin."""
    reward_scale: float = 0.01
    """Rewards (seconds, up to ~1,500 per episode) are multiplied by this for learning."""
    critic_layer_norm: bool = False
    """LayerNorm after each hidden layer of the critics (as in RLPD)."""
    prior_data: str = "none"
    """'none', or 'planner': the planner's mission on the training layout as fixed prior transitions."""
    prior_fraction: float = 0.5
    """Share of each batch drawn from the prior data (RLPD's symmetric sampling: 0.5); 0: none, so the
    prior data serve only as the guide of ``bc_weight`` (cloning without the transitions)."""
    prior_margin_m: float = 0.5
    """The prior mission's visit points stay this far [m] inside the readable discs, so that a policy
    within this of them still reads every BD."""
    prior_robust_m: float = 0.0
    """The prior mission's hover points are moved (within 3 m) to where a miss of up to this [m] reads the
    same BDs at least worst-case cost (0: as planned)."""
    final_lr_fraction: float = 1.0
    """The actor's and critics' learning rates fall linearly over the run's updates to this fraction of
    ``actor_lr`` and ``critic_lr`` (1: constant, the paper's)."""
    bc_weight: float = 0.0
    """Weight of the behaviour-cloning term E_s[|tanh(mu(s)) - a_guide(s)|^2] in the actor loss, a_guide the
    prior data's guide (the planner's plan continued from s), over every sampled state s."""
    actor_rl_weight: float = 1.0
    """Weight of SAC's own actor loss E[alpha log pi - min Q] (eq. (22)); 0 with ``bc_weight`` > 0: the actor
    only clones the guide (behaviour cloning alone, an ablation; the critics still learn, unused)."""

    _OPTIONAL: ClassVar[tuple[str, ...]] = ("target_entropy",)

    def __post_init__(self) -> None:
        check_hyperparameters(
            self,
            "sac",
            {
                "total_steps": integer(1),
                "num_envs": integer(1, 4096),
                "updates_per_step": number(0, 64, low_open=True),
                "hidden": widths(),
                "gamma": number(0, 1),
                "tau": number(0, 1, low_open=True),
                "actor_lr": number(0, 1, low_open=True),
                "critic_lr": number(0, 1, low_open=True),
                "alpha_lr": number(0, 1, low_open=True),
                "init_alpha": number(0, 1e3, low_open=True),
                "target_entropy": number(-1e3, 1e3),
                "target_entropy_scale": number(0, 100),
                "batch_size": integer(1, 1 << 16),
                "buffer_size": integer(1),
                "learning_starts": integer(0),
                "reward_scale": number(0, 1e3, low_open=True),
                "critic_layer_norm": choice(False, True),
                "prior_data": choice("none", "planner"),
                "prior_fraction": number(0, 1),
                "prior_margin_m": number(0, 100),
                "bc_weight": number(0, 1e6),
                "final_lr_fraction": number(0, 1),
                "prior_robust_m": number(0, 10),
                "actor_rl_weight": number(0, 1e3),
            },
        )
        if self.actor_rl_weight == 0 and not (self.prior_data != "none" and self.bc_weight > 0):
            raise ConfigError(
                "sac.actor_rl_weight = 0 leaves the actor nothing to learn: allowed only with "
                "sac.prior_data = 'planner' and sac.bc_weight > 0 (behaviour cloning alone)"
            )
        if self.total_steps % self.num_envs:
            raise ConfigError(
                f"sac.total_steps = {self.total_steps} is invalid: allowed is a multiple of num_envs = {self.num_envs}"
            )
        if self.buffer_size % self.num_envs:
            raise ConfigError(
                f"sac.buffer_size = {self.buffer_size} is invalid: allowed is a multiple of num_envs = {self.num_envs}"
            )

    @property
    def updates_per_iteration(self) -> int:
        return max(1, round(self.updates_per_step * self.num_envs))

    @property
    def steps_per_iteration(self) -> int:
        """Environment steps (all parallel envs) of one iteration."""
        return self.num_envs

    @property
    def first_update_iteration(self) -> int:
        """The first iteration that updates: the one after which ``max(learning_starts, batch_size)``
        environment steps have been taken."""
        return -(-max(self.learning_starts, self.batch_size) // self.num_envs) - 1

    @property
    def total_updates(self) -> int:
        """Gradient updates of a whole run (the iterations from the first update on)."""
        iterations = self.total_steps // self.num_envs - self.first_update_iteration
        return max(1, iterations * self.updates_per_iteration)

    def learning_rate(self, lr: float) -> "Any":
        """``lr``, or its linear fall to ``final_lr_fraction`` of it over :attr:`total_updates`."""
        if self.final_lr_fraction == 1.0:
            return lr
        import optax  # only when a schedule is asked for: this module stays free of JAX

        return optax.linear_schedule(lr, lr * self.final_lr_fraction, self.total_updates)
