"""Learning setups: named sets of MDP options and hyperparameters, applied before the user's ``--set``.

- ``paper``: the paper's MDP (polar move (a_f, a_r), eqs. (16)-(19)) and plain
  SAC (Algorithm 1) / AC: nothing changed.
- ``guided`` (the default of ``mauav run`` and ``reproduce``): the agent names
  its hover point directly (``mdp.action = "target"``) and sees how many steps
  in a row read nothing (``mdp.observe_idle``), for every algorithm, so SAC
  against AC stays fair; and SAC learns from the planner's
  mission on its layout: those transitions are half of every batch
  (``sac.prior_data = "planner"``, RLPD-style), its actor is also pulled toward
  the plan continued from each sampled state (``sac.bc_weight``), its critics
  have LayerNorm and its entropy target is -3 dim(A) (an exploration of about
  a metre rather than ten, for discs of 7 m); the plan's hover points are moved
  to where a miss of up to 0.75 m reads the same BDs (``sac.prior_robust_m``) and
  the learning rates fall to a tenth by the end (``sac.final_lr_fraction``), so
  that the copy is precise and a small slip costs nothing. AC stays a plain
  advantage actor-critic.
- ``guided-rl``, ``guided-prior``, ``guided-bc``: ``guided`` taken apart for the
  ablation (no teacher; prior data without cloning; cloning alone, no RL loss).

docs/study.md has the measurements that chose them.
"""

import dataclasses

SETUP_PAPER = "paper"


@dataclasses.dataclass(frozen=True)
class Setup:
    """A named learning setup: ``--set`` overrides applied before the user's own."""

    name: str
    label: str  # how a result of this setup that learned from the planner is labelled: "planner-guided"
    description: str
    overrides: tuple[str, ...] = ()
    label_without_teacher: str = ""  # a learner of this setup that gets no teacher (default: label)

    def label_for(self, teacher: bool) -> str:
        """The setup's part of a result's label: it says whether the learner had the planner as teacher."""
        return self.label if teacher or not self.label_without_teacher else self.label_without_teacher

    def with_user_overrides(self, overrides: tuple[str, ...]) -> tuple[str, ...]:
        """This setup's overrides, then ``overrides`` (which win)."""
        return (*self.overrides, *overrides)


GUIDED_MDP = (
    "mdp.action=target",
    "mdp.observe_idle=true",
    "sac.critic_layer_norm=true",
    "sac.target_entropy_scale=3",
    "sac.final_lr_fraction=0.1",
    "sac.total_steps=100000",
)
"""``guided``'s MDP and SAC settings without the teacher (what ``guided-rl`` is)."""
TEACHER = ("sac.prior_data=planner", "sac.prior_margin_m=0", "sac.prior_robust_m=0.75")
"""The teacher: the planner's robust mission on the training layout (the prior data and the guide)."""

SETUPS: dict[str, Setup] = {
    "paper": Setup("paper", "paper setup", "the paper's MDP (polar moves) and plain SAC/AC"),
    "guided": Setup(
        "guided",
        "planner-guided",
        "target hover-point actions; SAC learns from the planner's robust mission (prior data, guide, LayerNorm)",
        (*GUIDED_MDP, *TEACHER, "sac.bc_weight=1000"),
        label_without_teacher="guided MDP, no teacher",
    ),
    # the ablation's parts of ``guided`` (docs/agents.md "Ablation"): each label says what the learner got
    "guided-rl": Setup(
        "guided-rl",
        "guided MDP, no teacher",
        "guided's MDP and SAC settings (target actions, idle count, LayerNorm, entropy, falling rates), no teacher",
        GUIDED_MDP,
    ),
    "guided-prior": Setup(
        "guided-prior",
        "planner's mission as prior data, no cloning",
        "guided without behaviour cloning: the planner's robust mission is half of every batch (RLPD)",
        (*GUIDED_MDP, *TEACHER, "sac.bc_weight=0"),
        label_without_teacher="guided MDP, no teacher",
    ),
    "guided-bc": Setup(
        "guided-bc",
        "cloning the planner, no RL loss",
        "guided's actor trained by behaviour cloning toward the planner's robust plan alone: no RL actor "
        "loss, no prior transitions in the batch",
        (*GUIDED_MDP, *TEACHER, "sac.bc_weight=1000", "sac.prior_fraction=0", "sac.actor_rl_weight=0"),
        label_without_teacher="guided MDP, no teacher",
    ),
}
DEFAULT_SETUP = "guided"


def get_setup(name: str) -> Setup:
    from mauav.config import ConfigError

    if name not in SETUPS:
        raise ConfigError(f"setup {name!r} is unknown: allowed is one of {', '.join(SETUPS)}")
    return SETUPS[name]


def apply_setup(setup: Setup, config, agent_sections: tuple[str, ...]):
    """``config`` with the setup's scenario overrides, and the setup's hyperparameters by algorithm.

    Returns ``(config, {algorithm: {field: raw value}})``; ``agent_sections`` are the
    algorithm names (their ``--set`` sections).
    """
    from mauav.scenario_file import parse_overrides

    scenario, agents = {}, {name: {} for name in agent_sections}
    for key, value in parse_overrides(setup.overrides).items():
        section, _, field = key.partition(".")
        if section in agents:
            agents[section][field] = value
        else:
            scenario[key] = value
    return config.with_overrides(scenario), agents
