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
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

import mauav.env  # noqa: F401  (sets synchronous CPU dispatch before JAX starts)
from mauav.config import preset
from mauav.env import make_env
from mauav.env.closed_loop import closed_loop_plan
from mauav.env.layout import layout_from_seed
from mauav.env.uncertainty import closed_loop_draw, draw_worlds, monte_carlo_closed_loop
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
    layout = layout_from_seed(args.layout_seed, base.scenario)
    radii, _ = readable_radii_m(base, get_antenna(args.antenna), None, base.scenario.num_bds)
    env, params = make_env(config, args.antenna, layout)
    nominal = plan_mission(base, layout, args.antenna)
    flight = closed_loop_plan(nominal.actions, nominal.trajectory.served)
    key = jax.random.PRNGKey(args.layout_seed)
    # the closed loop in every draw (its repairs), each draw flown once more step by step, and the
    # planner told that draw's true positions: the same worlds throughout (the same key and draws)
    batch = monte_carlo_closed_loop(env, params, flight, radii, key, args.draws, STEPS)
    worlds, _ = draw_worlds(config, layout, key, args.draws, STEPS)
    speed = base.scenario.speed_m_s
    rows, turning, oracle = [], 0.0, 0.0
    for d in range(args.draws):
        one = closed_loop_draw(env, params, flight, radii, key, args.draws, d, STEPS)
        truth = dataclasses.replace(layout, bd_xy_m=np.asarray(worlds.bd_xy_m[d]))
        told = plan_mission(base, truth, args.antenna)
        flown = one.summary
        rows.append(
            (
                flown.mission_time_s,
                flown.distance_m,
                flown.mission_time_s - flown.distance_m / speed,
                flown.steps,
                told.summary.mission_time_s,
                told.tour_length_m,
                told.summary.mission_time_s - told.tour_length_m / speed,
            )
        )
        if d < args.replays:  # each step's turning as flown, and from the least-turning start of what it read
            path = one.trajectory
            for t in np.nonzero(path.served.any(axis=1))[0]:
                _, _, times = start_turn_times(
                    jnp.asarray(path.positions_m[t + 1], jnp.float32),
                    jnp.asarray(path.served[t]),
                    jnp.asarray(path.bd_xy_m, jnp.float32),
                    config,
                    env.antenna,
                )
                turning += float(path.ma_time_s[t])
                oracle += float(jnp.min(times))
    r = np.asarray(rows).mean(axis=0)
    print(f"{args.antenna.upper()}, sigma {args.sigma:g} m, layout {args.layout_seed}, {args.draws} draws")
    print(f"closed loop : {r[0]:6.2f} s, {r[1]:6.1f} m flown, {r[2]:5.2f} s at hover points, "
          f"{r[3]:5.1f} decisions, {batch.repairs.mean():4.1f} repairs")  # fmt: skip
    print(f"clairvoyant : {r[4]:6.2f} s, {r[5]:6.1f} m tour,  {r[6]:5.2f} s at hover points")
    print(f"ratio {r[0] / r[4]:.3f}; the gap {r[0] - r[4]:.2f} s: {(r[1] - r[5]) / speed:.2f} s of distance, "
          f"{r[2] - r[6]:.2f} s at hover points")  # fmt: skip
    n = min(args.replays, args.draws)
    if n:
        print(f"MA turning per mission ({n} replays): {turning / n:.2f} s as flown, "
              f"{oracle / n:.2f} s started at the least-turning pointing of what each step read")  # fmt: skip


if __name__ == "__main__":
    main()
