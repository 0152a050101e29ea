"""Generalist training runs on disk, and the weights files they export.

A run directory holds ``run.json`` (antenna, hyperparameters, scenario, seed,
version), ``checkpoint.msgpack`` (the whole train state, written atomically
every ``checkpoint_every_s``, at the end and on Ctrl-C), ``metrics.jsonl`` and
``metrics.csv`` (one row per evaluation: the training batch's mean and
best-of-N mission time and the greedy mission time on the fixed validation
layouts; the files of ``mauav train``, :mod:`mauav.runs.metrics`),
``latest-weights.msgpack`` (the network at the last checkpoint) and, once the
run is complete, ``weights.msgpack`` (the final network, what ``mauav plan
--method policy --weights`` loads).

A resume is refused, naming each field, when the run's spec differs from the
checkpoint's (:func:`mauav.runs.spec.dict_differences`, as ``mauav train``
does). Every gradient step draws its layouts from ``fold_in(seed, step)``, so a
resumed run continues exactly as an uninterrupted one would.
"""

import dataclasses
import hashlib
import json
import time
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav import __version__
from mauav.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from mauav.config import Config, ConfigError
from mauav.env import layout_from_seed, make_env
from mauav.fileio import directory_lock, write_json_atomic
from mauav.generalist.config import GeneralistConfig
from mauav.generalist.decoding import decode_batch
from mauav.generalist.instances import instance_from_layout, random_instances
from mauav.generalist.model import Generalist
from mauav.generalist.seeds import layout_seeds
from mauav.generalist.training import TrainState, make_optimizer, train_step
from mauav.generalist.weights import export_weights, load_weights
from mauav.interrupts import stop_requested
from mauav.physics.antennas import get_antenna
from mauav.physics.link import bd_radii_m
from mauav.runs.metrics import TrainingDiverged, read_metrics, read_metrics_csv, write_metrics
from mauav.runs.progress import Progress
from mauav.runs.spec import dict_differences
from mauav.runs.training import Interrupted

CHECKPOINT = "checkpoint.msgpack"
WEIGHTS = "weights.msgpack"
"""The final network, written once the run is complete."""
LATEST_WEIGHTS = "latest-weights.msgpack"
"""The network at the last checkpoint (of a run still under way or interrupted)."""


RESUMABLE = ("iterations", "checkpoint_every_s")
"""Hyperparameters a resumed run may change: they do not change the steps already taken."""
SILENT_DEFAULTS = {"turning_slope": True, "score_share": GeneralistConfig.score_share}
"""Hyperparameters added after runs were written, left out of a run's spec at the value those runs trained
with, so that they still resume."""


def _radius(config: Config, antenna: str) -> float:
    radii, contiguous = bd_radii_m(config, antenna, None, 1)
    if not contiguous or np.isnan(radii[0]):
        raise ConfigError(
            f"the generalist needs a readable disc around each BD; the {get_antenna(antenna).label} has none "
            "under this configuration (see mauav link-budget)"
        )
    return float(radii[0])


class GeneralistRun:
    """One seed's training run in ``out`` (see the module docstring)."""

    def __init__(
        self,
        out: Path,
        antenna: str,
        gcfg: GeneralistConfig,
        seed: int,
        config: Config,
        init_weights: str | Path | None = None,
    ) -> None:
        self.out = Path(out)
        self.antenna = get_antenna(antenna).name
        self.gcfg = gcfg  # valid: a GeneralistConfig validates itself when it is made
        if config.scenario.return_to_start:
            raise ConfigError(
                "scenario.return_to_start is not supported in generalist training (its layouts start at "
                "random corners); train without it: planning a return-to-base mission still works"
            )
        self.seed = int(seed)
        self.config = config
        self.radius_m = _radius(config, antenna)
        self.optimizer = make_optimizer(gcfg.learning_rate, gcfg.max_grad_norm)
        self._models: dict[int, tuple[Generalist, Any]] = {}
        self._init_variables: Any = None  # fine-tuning: the weights file's network, step 0
        self._init_spec: dict[str, Any] | None = None  # and what identifies that file, in the run's spec
        if init_weights is not None:  # checked now, in one line
            w = load_weights(init_weights, self.antenna)
            if w.net != self.gcfg.net() or w.radius_share != self.gcfg.radius_share:
                raise ConfigError(
                    f"--init-weights {str(init_weights)!r} has another network ({w.net.to_dict()}, "
                    f"radius_share {w.radius_share}) than generalist.* here: set the same sizes"
                )
            self._init_variables = w.variables
            self._init_spec = {
                "sha256": hashlib.sha256(Path(init_weights).read_bytes()).hexdigest(),
                "iteration": int(w.meta.get("iteration", 0)),
            }

    # -------------------------------------------------------------- spec
    def spec(self) -> dict[str, Any]:
        """What defines the run; a resume may change only ``RESUMABLE`` fields (train longer, save more often)."""
        fields = dataclasses.asdict(self.gcfg)
        return {
            "kind": "generalist",
            "antenna": self.antenna,
            "generalist": {
                k: v
                for k, v in fields.items()
                if k not in RESUMABLE and not (k in SILENT_DEFAULTS and v == SILENT_DEFAULTS[k])
            },
            "scenario": self.config.to_dict(),
            "seed": self.seed,
            **({"init_weights": self._init_spec} if self._init_spec is not None else {}),
        }

    def _generalist(self, env) -> Generalist:
        """The run's model in ``env`` (its network sizes and the hyperparameters that shape a rollout)."""
        g = self.gcfg
        return Generalist(g.net(), env, g.radius_share, g.ma_pointing, g.turning_slope)

    def model(self, k_pad: int) -> tuple[Generalist, Any]:
        """The model and env params of one padded size (the env's K fixes its shapes)."""
        if k_pad not in self._models:
            side = max(self.gcfg.side_max_m, self.config.scenario.side_m)
            config = self.config.with_overrides({"scenario.num_bds": k_pad, "scenario.side_m": side})
            env, params = make_env(config, self.antenna)
            self._models[k_pad] = (self._generalist(env), params)
        return self._models[k_pad]

    def buckets(self, iteration: int) -> tuple[int, int, int]:
        """(padded K, fewest K, most K) of the layouts of gradient step ``iteration``."""
        g = self.gcfg
        rng = np.random.default_rng([self.seed, iteration])
        k = int(rng.integers(g.k_min, g.k_max + 1))
        pad = -(-k // g.k_bucket) * g.k_bucket
        return pad, max(g.k_min, pad - g.k_bucket + 1), min(g.k_max, pad)

    def initial_state(self, fine_tune: bool = True) -> TrainState:
        """Step 0: a fresh network, or with ``fine_tune`` the ``init_weights`` file's if one was given."""
        model, _ = self.model(self.buckets(0)[0])
        variables = model.init(jax.random.PRNGKey(self.seed))
        if fine_tune and self._init_variables is not None:
            variables = self._init_variables
        return TrainState(variables, self.optimizer.init(variables), jnp.zeros((), jnp.int32))

    # -------------------------------------------------------------- validation
    def validation(self):
        if not hasattr(self, "_validation"):
            config = self.config.with_overrides({"scenario.num_bds": 20, "scenario.side_m": 200.0})
            env, params = make_env(config, self.antenna)
            model = self._generalist(env)
            insts = [
                instance_from_layout(
                    layout_from_seed(seed, config.scenario), np.full(20, self.radius_m), config
                )
                for seed in layout_seeds("validation", self.gcfg.eval_layouts)
            ]
            batch = jax.tree.map(lambda *x: jnp.stack(x), *insts)
            self._validation = (model, batch, params)
        return self._validation

    def evaluate(self, variables: Any) -> tuple[float, float]:
        """(mean greedy mission time [s], share of layouts all read) on the validation layouts."""
        model, batch, params = self.validation()
        greedy, _ = decode_batch(model, variables, batch, jax.random.PRNGKey(0), params, 0)
        return float(jnp.mean(greedy.mission_time_s)), float(jnp.mean(greedy.all_read))

    # -------------------------------------------------------------- the loop
    def train(self, resume: bool = False, progress: bool = True) -> TrainState:
        with directory_lock(self.out, "generalist run"):
            return self._train(resume, progress)

    def _train(self, resume: bool, progress: bool) -> TrainState:
        out = self.out
        spec_file = out / "run.json"
        if resume:
            state, rows = self._load_for_resume()
        else:
            if (out / CHECKPOINT).exists():
                raise ConfigError(
                    f"{str(out)!r} already holds a generalist run; use --resume or another --out"
                )
            write_json_atomic(
                spec_file, {**self.spec(), "iterations": self.gcfg.iterations, "version": __version__}
            )
            state, rows = self.initial_state(), []
        start = int(state.iteration)
        total = self.gcfg.iterations
        bar = Progress(
            total, start, progress, f"generalist {get_antenna(self.antenna).label} seed {self.seed}"
        )
        wall0 = time.perf_counter() - (rows[-1]["wall_s"] if rows else 0.0)
        last_save = time.perf_counter()
        window: list[dict[str, float]] = []
        try:
            for it in range(start, total):
                pad, lo, hi = self.buckets(it)
                model, params = self.model(pad)
                key = jax.random.fold_in(jax.random.PRNGKey(self.seed), it)
                k_inst, k_step = jax.random.split(key)
                insts = random_instances(
                    k_inst, self.gcfg.layouts_per_batch, pad, lo, hi, self.radius_m, self.gcfg, params.config
                )
                g = self.gcfg
                state_before = state
                state, metrics = train_step(
                    model,
                    g.learning_rate,
                    g.max_grad_norm,
                    state,
                    insts,
                    k_step,
                    params,
                    g.samples,
                    g.multistart,
                    g.gradient(),
                )
                window.append({k: float(v) for k, v in metrics.items()})
                if not np.isfinite(window[-1]["loss"]):
                    self._save(state_before, rows)
                    raise TrainingDiverged(
                        f"training diverged: the loss of generalist seed {self.seed} is not finite at step "
                        f"{it}; lower --set generalist.learning_rate=... (the checkpoint and metrics up to "
                        "there are kept)"
                    )
                done = it + 1
                if done % self.gcfg.eval_every == 0 or done == total:
                    val, full = self.evaluate(state.variables)
                    rows.append(
                        {
                            "iteration": done,
                            "wall_s": round(time.perf_counter() - wall0, 2),
                            "train_mission_s": float(np.mean([w["mission_time_s"] for w in window])),
                            "train_best_of_samples_s": float(
                                np.mean([w["best_of_samples_s"] for w in window])
                            ),
                            "val_greedy_mission_s": val,
                            "val_all_read": full,
                        }
                    )
                    window = []
                    if bar.bar is not None:
                        bar.bar.set_postfix_str(f"validation greedy {val:.2f} s")
                if bar.bar is not None:
                    bar.bar.update(1)
                if stop_requested() and done < total:
                    self._save(state, rows)
                    raise Interrupted(
                        f"generalist seed {self.seed} stopped at step {done} of {total}; its checkpoint "
                        f"is saved in {str(out)!r} (the network so far: {LATEST_WEIGHTS}): rerun with --resume"
                    )
                if time.perf_counter() - last_save > self.gcfg.checkpoint_every_s:
                    self._save(state, rows)
                    last_save = time.perf_counter()
        finally:
            bar.close()
        self._save(state, rows)
        return state

    # -------------------------------------------------------------- files
    def _meta(self, state: TrainState) -> dict[str, Any]:
        return {"version": __version__, "spec": self.spec(), "iteration": int(state.iteration)}

    def _save(self, state: TrainState, rows: list[dict]) -> None:
        """Metrics, checkpoint and the network so far; the final weights too once the run is complete."""
        write_metrics(self.out, rows)
        save_checkpoint(self.out / CHECKPOINT, state, self._meta(state))
        done = int(state.iteration)
        export_weights(self.out / LATEST_WEIGHTS, state.variables, self.antenna, self.gcfg, done, rows)
        if done >= self.gcfg.iterations:
            export_weights(self.out / WEIGHTS, state.variables, self.antenna, self.gcfg, done, rows)

    def _load_for_resume(self) -> tuple[TrainState, list[dict]]:
        path = self.out / CHECKPOINT
        if not path.exists():
            raise CheckpointError(
                f"no checkpoint in {str(self.out)!r} to resume (run without --resume first)"
            )
        want = json.loads(json.dumps(self.spec()))  # as saved: tuples become lists

        def check(meta: dict[str, Any]) -> None:
            got = meta.get("spec")
            if not isinstance(got, dict):
                raise CheckpointError(f"checkpoint {str(path)!r} does not say which run it belongs to")
            differences = dict_differences(got, want)
            if differences:
                raise CheckpointError(
                    f"checkpoint {str(path)!r} belongs to another run ({'; '.join(differences)})"
                )

        state, _ = load_checkpoint(path, self.initial_state(fine_tune=False), check_meta=check)
        # metrics.jsonl since 0.11.0; a run written before it has metrics.csv alone
        rows = read_metrics(self.out)
        if not rows and (self.out / "metrics.csv").is_file():
            rows = read_metrics_csv(self.out / "metrics.csv")
        it = int(state.iteration)
        return state, [r for r in rows if r["iteration"] <= it]
