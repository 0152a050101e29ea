"""Where one ``mauav plan`` call's time goes: the call under cProfile, its cumulative times printed.

Usage: python benchmarks/plan_profile.py [ARGS ...]   (default: --layout-seed 7 --method policy --json)

Read the rows of JAX's ``compile_or_get_cached`` (compiling, or loading from the persistent cache),
``trace_to_jaxpr`` (tracing) and ``_find_and_load`` (imports). Profiling inflates Python-heavy parts.
"""

import cProfile
import pstats
import sys

from mauav.cli.main import main


def run(args: list[str]) -> None:
    try:
        main(args)
    except SystemExit:
        pass


if __name__ == "__main__":
    args = sys.argv[1:] or ["plan", "--layout-seed", "7", "--method", "policy", "--json"]
    profile = cProfile.Profile()
    profile.runcall(run, args)
    pstats.Stats(profile).sort_stats("cumulative").print_stats(40)
