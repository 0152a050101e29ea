"""Environment throughput: jitted, vmapped env steps per second, and the Gymnasium adapter's latency.

Usage: python benchmarks/env_throughput.py [--steps 2000] [--num-bds 20]

Each batch size runs ``--steps`` scanned steps of random actions with
gymnax auto-reset, compiled once and timed over a second call (best of 3).
"""

import argparse
import os
import platform
import time

import gymnasium
import jax
import numpy as np

import mauav
import mauav.env
from mauav.config import preset
from mauav.env import DataCollectionEnv, make_env
from mauav.physics.antennas import ANTENNAS


def scanned_steps_per_s(env: DataCollectionEnv, params, batch: int, steps: int) -> float:

    def run(key):
        keys = jax.random.split(key, batch)
        _, states = jax.vmap(env.reset, in_axes=(0, None))(keys, params)

        def body(carry, _):
            states, key = carry
            key, k_act, k_step = jax.random.split(key, 3)
            actions = jax.random.uniform(k_act, (batch, env.action_dim), minval=-1, maxval=1)
            _, states, rewards, *_ = jax.vmap(env.step, in_axes=(0, 0, 0, None))(
                jax.random.split(k_step, batch), states, actions, params
            )
            return (states, key), rewards.sum()

        return jax.lax.scan(body, (states, key), None, length=steps)[1].sum()

    fn = jax.jit(run)
    jax.block_until_ready(fn(jax.random.PRNGKey(0)))
    best = float("inf")
    for rep in range(3):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(jax.random.PRNGKey(rep + 1)))
        best = min(best, time.perf_counter() - t0)
    return batch * steps / best


def adapter_latency_us(antenna: str, steps: int) -> float:
    env = gymnasium.make(f"mauav/MAUAV-{antenna.upper()}-v0").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps + 100, env.action_space.shape[0])).astype(np.float32)
    for a in actions[:100]:
        env.step(a)
    total = 0.0
    for a in actions[100:]:
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(a)
        total += time.perf_counter() - t0
        if terminated or truncated:
            env.reset()
    return total / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--num-bds", type=int, default=20)
    args = parser.parse_args()
    print(
        f"mauav {mauav.__version__}, jax {jax.__version__}, {jax.devices()[0].platform}, "
        f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}"
    )
    print(f"K = {args.num_bds}, random actions, auto-reset, {args.steps} scanned steps per call")
    for antenna in ANTENNAS:
        env, params = make_env(preset("paper").with_overrides({"scenario.num_bds": args.num_bds}), antenna)
        for batch in (1, 64, 1024):
            steps = args.steps if batch < 1024 else max(args.steps // 4, 100)
            rate = scanned_steps_per_s(env, params, batch, steps)
            print(f"{antenna.upper():3s} batch {batch:5d}: {rate:12,.0f} env steps/s")
    for antenna in ("ma", "fpa"):
        print(
            f"{antenna.upper():3s} Gymnasium adapter step: {adapter_latency_us(antenna, args.steps):.1f} us"
        )


if __name__ == "__main__":
    main()
