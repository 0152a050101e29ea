"""Prior data for off-policy learners: the planner's mission on the training layout as transitions.

With ``sac.prior_data = "planner"`` a training run plans the mission of its
antenna on its fixed layout (the close-enough planner, its visit points
``sac.prior_margin_m`` inside the readable discs), replays
it through the agent's action space and hands the transitions to the learner,
which draws a share of every batch from them (docs/study.md). They are
saved as ``prior.json`` in the run directory when the run starts; a resumed or
evaluated run reads that file, so it keeps exactly the data it started with
(the planner's search is time-limited, so a new plan could differ).
"""

from pathlib import Path
from typing import Any

import numpy as np

from mauav.config import ConfigError
from mauav.env import DataCollectionEnv, EnvParams
from mauav.env.plan import plan_transitions
from mauav.env.rollout import rollout_actions
from mauav.fileio import read_document, write_json_atomic
from mauav.physics.link import coverage_radius_m
from mauav.planners.guide import make_plan_guide, plan_guide_data
from mauav.planners.robust import robust_actions

PRIOR_FILE = "prior.json"
PLAN_WORK_FACTOR = 3
"""The prior mission's planner gets this many times its default rounds (``planners.base.default_rounds``):
the learner copies the prior, so a tour left worse than usual costs every seed. A bound by work, so the
prior, and every run that learns from it, is the same under any load."""
FIELDS = ("obs", "action", "reward", "next_obs", "terminated")


class PriorDataError(ConfigError):
    """The prior data cannot be made or read (one line)."""


def uses_prior(agent_config: Any) -> bool:
    """True when ``agent_config`` asks for prior data."""
    return getattr(agent_config, "prior_data", "none") != "none"


def planner_transitions(
    env: DataCollectionEnv, params: EnvParams, margin_m: float, robust_m: float = 0.0
) -> dict[str, Any]:
    """The planner's mission on ``params``' layout (visit points ``margin_m`` inside the readable discs,
    then moved where misses of up to ``robust_m`` read the same BDs: ``planners.robust``) as agent
    transitions, its guide, and what it achieved."""
    from mauav.planners import PlannerOptions, plan_mission
    from mauav.planners.base import default_rounds

    config = params.config
    radius, _, _ = coverage_radius_m(config, env.antenna)
    if radius is None:
        raise PriorDataError(
            f"no prior data: the {env.antenna.label} can read no BD under this configuration"
        )
    margin = min(margin_m, 0.5 * radius)  # a small disc keeps half its radius
    rounds = PLAN_WORK_FACTOR * default_rounds(config.scenario.num_bds)
    plan = plan_mission(
        config, params.layout, env.antenna, PlannerOptions(max_rounds=rounds, margin_m=margin)
    )
    actions = robust_actions(env, params, plan.actions, robust_m)
    data = plan_transitions(env, params, actions)
    _, teacher = rollout_actions(env, params, actions)
    return {
        "guide": plan_guide_data(env, params, actions),
        "teacher": teacher.to_dict(),  # the robust mission itself, flown: what the learner copies
        "source": "planner",
        "margin_m": margin,
        "robust_m": robust_m,
        "all_read": bool(data["terminated"][-1]) if len(data["terminated"]) else False,
        "episode_return": float(np.sum(data["reward"])),
        **{name: data[name].tolist() for name in FIELDS},
    }


def teacher_summary(out: Path) -> dict[str, Any] | None:
    """The mission of the teacher (the robust plan) a run in ``out`` learned from, or None (no prior data,
    or a prior file written before mauav 0.5.0)."""
    path = Path(out) / PRIOR_FILE
    if not path.is_file():
        return None
    doc = read_document(path, "prior data file", PriorDataError)
    return doc.get("teacher") if isinstance(doc, dict) else None


def load_or_make_prior(
    out: Path | None, env: DataCollectionEnv, params: EnvParams, margin_m: float, robust_m: float = 0.0
):
    """The run's prior data: read from ``out/prior.json``, else planned (and saved there if ``out``)."""
    path = None if out is None else Path(out) / PRIOR_FILE
    if path is not None and path.is_file():
        doc = read_document(path, "prior data file", PriorDataError)
    else:
        doc = planner_transitions(env, params, margin_m, robust_m)
        if path is not None:
            write_json_atomic(path, doc)
    return prior_replay(doc, env, params, path)


def prior_replay(doc: Any, env: DataCollectionEnv, params: EnvParams, path: Path | None = None):
    """The :class:`~mauav.agents.replay.PriorData` of a prior data document (checked against the env)."""
    import jax.numpy as jnp

    from mauav.agents.replay import PriorData, Replay

    where = f"prior data {str(path)!r}" if path is not None else "prior data"
    try:
        arrays = {name: np.asarray(doc[name], np.float32) for name in FIELDS}
    except (KeyError, TypeError, ValueError):
        raise PriorDataError(f"{where}: expected the fields {', '.join(FIELDS)} as numeric lists") from None
    n = len(arrays["reward"])
    shapes = {
        "obs": (n, env.obs_dim),
        "action": (n, env.action_dim),
        "reward": (n,),
        "next_obs": (n, env.obs_dim),
        "terminated": (n,),
    }
    if n == 0 or any(arrays[k].shape != shape for k, shape in shapes.items()):
        raise PriorDataError(f"{where}: its transitions do not fit this environment (K, antenna)")
    if not all(np.isfinite(a).all() for a in arrays.values()):
        raise PriorDataError(f"{where}: holds non-finite values")
    guide = doc.get("guide")
    try:
        hover = np.asarray([guide[n] for n in ("x_m", "y_m", "theta_init", "phi_init")], np.float64)
        serves = np.asarray(guide["serves"], bool)
    except (KeyError, TypeError, ValueError):
        raise PriorDataError(f"{where}: its guide needs x_m, y_m, theta_init, phi_init and serves") from None
    if hover.ndim != 2 or serves.shape != (hover.shape[1], env.num_bds) or not np.isfinite(hover).all():
        raise PriorDataError(f"{where}: its guide does not fit this environment (K)")
    transitions = Replay(**{k: jnp.asarray(v) for k, v in arrays.items()})
    return PriorData(transitions, make_plan_guide(env, params, guide))
