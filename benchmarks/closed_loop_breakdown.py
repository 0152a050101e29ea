"""Where a closed-loop mission loses to the clairvoyant planner's: distance, time at hover points, MA turning.

    python benchmarks/closed_loop_breakdown.py [--sigma 5] [--layout-seed 900000] [--draws 10]
        [--replays 5] [--antenna ma]

K = 20, L = 200 m, the mean channel, 300 steps; the closed loop (plan + repair, ``env.closed_loop``) of
the nominal plan against the planner told each draw's true positions (``planners.clairvoyant``), on
the same draws. Prints, per mission on average: the mission time, the distance flown, the time at hover
points (mission time minus distance / speed: MA turning and reading), the decisions and repairs; then,
replaying the first ``--replays`` closed-loop flights step by step in their true worlds, the MA's
turning time as flown and as it would be had each step started at the least-turning pointing of the BDs
it actually read, at their true angles (an oracle: what knowing the truth at each hover point is worth
in turning alone). The layout seed defaults to the validation range (``generalist.seeds``).
"""

import argparse

import jax
import jax.numpy as jnp
import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import make_env
from mauav.env.closed_loop import approach_step_m, closed_loop_plan
from mauav.env.core import PhysicalAction
from mauav.env.layout import layout_from_seed
from mauav.env.uncertainty import _fly_one_closed_loop, draw_worlds, probe_steps
from mauav.physics.antennas import get_antenna
from mauav.physics.link import readable_radii_m
from mauav.physics.start_pointing import start_turn_times
from mauav.planners import plan_mission

STEPS = 300


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sigma", type=float, default=5.0, help="position error per axis [m]")
    parser.add_argument("--layout-seed", type=int, default=900_000)
    parser.add_argument("--draws", type=int, default=10)
    parser.add_argument("--replays", type=int, default=5)
    parser.add_argument("--antenna", default="ma")
    args = parser.parse_args()
    base = preset("paper").with_overrides({"mdp.max_steps": STEPS})
    config = base.with_overrides({"scenario.position_error_m": args.sigma})
    k = base.scenario.num_bds
    layout = layout_from_seed(args.layout_seed, base.scenario)
    radii, _ = readable_radii_m(base, get_antenna(args.antenna), None, k)
    radius = np.broadcast_to(np.asarray(radii, np.float32), (k,))
    env, params = make_env(config, args.antenna, layout)
    nominal = plan_mission(base, layout, args.antenna)
    flight = closed_loop_plan(nominal.actions, nominal.trajectory.served)
    worlds, _ = draw_worlds(config, layout, jax.random.PRNGKey(args.layout_seed), args.draws, STEPS)
    step_m = jnp.asarray(approach_step_m(args.sigma, radius), jnp.float32)
    known = jnp.asarray(layout.bd_xy_m, jnp.float32)
    speed = base.scenario.speed_m_s
    step_fn = jax.jit(env.step_physical)
    rows, turning, oracle = [], 0.0, 0.0
    for d in range(args.draws):
        truth = jax.tree.map(lambda leaf, d=d: leaf[d], worlds)
        world = params.replace(layout=truth)
        flown = _fly_one_closed_loop(
            env, world, flight, known, jnp.asarray(radius), step_m, STEPS, probe_steps(config)
        )
        told = plan_mission(base, truth, args.antenna)
        end = flown.final
        rows.append(
            (
                float(end.mission_time_s),
                float(end.distance_m),
                float(end.mission_time_s) - float(end.distance_m) / speed,
                int(flown.steps),
                int(flown.repairs),
                told.summary.mission_time_s,
                told.tour_length_m,
                told.summary.mission_time_s - told.tour_length_m / speed,
            )
        )
        if d < args.replays:  # the same flight again, step by step, for each step's turning
            _, state = env.reset_env(jax.random.PRNGKey(0), world)
            for action in np.asarray(flown.actions[: int(flown.steps)]):
                _, state, _, _, info = step_fn(state, PhysicalAction(*map(jnp.float32, action)), world)
                served = np.asarray(info["served"])
                if served.any():
                    _, _, times = start_turn_times(
                        jnp.asarray(action[4:6]), jnp.asarray(served), truth.bd_xy_m, config, env.antenna
                    )
                    turning += float(info["ma_time_s"])
                    oracle += float(jnp.min(times))
    r = np.asarray(rows).mean(axis=0)
    print(f"{args.antenna.upper()}, sigma {args.sigma:g} m, layout {args.layout_seed}, {args.draws} draws")
    print(f"closed loop : {r[0]:6.2f} s, {r[1]:6.1f} m flown, {r[2]:5.2f} s at hover points, "
          f"{r[3]:5.1f} decisions, {r[4]:4.1f} repairs")  # fmt: skip
    print(f"clairvoyant : {r[5]:6.2f} s, {r[6]:6.1f} m tour,  {r[7]:5.2f} s at hover points")
    print(f"ratio {r[0] / r[5]:.3f}; the gap {r[0] - r[5]:.2f} s: {(r[1] - r[6]) / speed:.2f} s of distance, "
          f"{r[2] - r[7]:.2f} s at hover points")  # fmt: skip
    n = min(args.replays, args.draws)
    if n:
        print(f"MA turning per mission ({n} replays): {turning / n:.2f} s as flown, "
              f"{oracle / n:.2f} s started at the least-turning pointing of what each step read")  # fmt: skip


if __name__ == "__main__":
    main()
