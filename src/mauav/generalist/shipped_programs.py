"""The generalist's traced programs shipped with the package, so that a user's first ``mauav plan --method
policy`` of the paper scenario does not trace them (docs/generalist.md "Speed").

The programs are ``jax.export`` files (``mauav.exported``) in
``exported.SHIPPED_FOLDER``, found by the same key as the user's stored ones:
the function, its static arguments (the model, hence the scenario and the
network sizes), the inputs' shapes and dtypes, the platform, and the
fingerprint of the code below the run machinery and of the jax, jaxlib and
flax versions. A shipped program is therefore used only by the code and the
libraries that traced it, for the shapes it was traced for; anywhere else the
call traces as it would without it (the same results, a slower first call).

``python -m mauav.generalist.shipped_programs`` plans what ``mauav plan
--layout-seed 7 --method policy`` and ``--layout-seeds 0:1000`` plan (the paper
preset, K = 20, one layout and a batch of more than ``planning.CHUNK`` layouts,
which every such batch shares, the policy's default options), for every antenna with shipped weights,
from an empty program folder, and keeps the generalist's programs that it
traced (and no others) in the package's folder. ``--check`` only says whether
the shipped programs are those (exit status 1 if not). Run it after a change
to the fingerprinted code or the libraries, and before a release.
"""

import argparse
import os
import sys
import tempfile
from pathlib import Path

from mauav import exported
from mauav.fileio import write_bytes_atomic
from mauav.jax_setup import CACHE_ENV

SHAPES = "the paper preset, K = 20, one layout and batches of more than 100, the policy's default options"
"""The calls whose programs are shipped (for every antenna with shipped weights)."""


def generalist_names() -> set[str]:
    """The function names of the generalist's stored programs (a program's file is ``name-key.jaxexport``)."""
    import mauav.generalist.planning  # noqa: F401  (makes the policy's CachedJit functions)

    return {
        exported.program_name(c.fun, "").removesuffix("-.jaxexport")
        for c in exported.REGISTERED
        if c.fun.__module__.startswith("mauav.generalist.")
    }


def traced_programs(folder: Path) -> dict[str, bytes]:
    """The generalist's programs (file name -> bytes) that planning ``SHAPES`` traces into an empty
    ``folder`` (this process must not have traced them before: run it in a fresh process)."""
    from mauav.config import preset
    from mauav.env.layout import layout_from_seed
    from mauav.generalist.planner import PolicyOptions, PolicyPlanner
    from mauav.generalist.planning import CHUNK
    from mauav.generalist.weights import SHIPPED

    saved_env, saved_shipped = os.environ.get(CACHE_ENV), exported.SHIPPED_FOLDER
    os.environ[CACHE_ENV] = str(folder)
    exported.SHIPPED_FOLDER = folder / "none"  # trace them all, load none
    try:
        config = preset("paper")
        layout = layout_from_seed(7, config.scenario)
        for antenna in SHIPPED:
            for count in (1, CHUNK + 1):  # a batch of more than CHUNK goes to the device CHUNK at a time
                PolicyPlanner().plan_batch(config, [layout] * count, antenna, PolicyOptions())
    finally:
        exported.SHIPPED_FOLDER = saved_shipped
        if saved_env is None:
            os.environ.pop(CACHE_ENV, None)
        else:
            os.environ[CACHE_ENV] = saved_env
    names = generalist_names()
    return {
        path.name: path.read_bytes()
        for path in sorted((folder / "programs").glob("*.jaxexport"))
        if path.name.rsplit("-", 1)[0] in names
    }


def shipped() -> set[str]:
    """The names of the programs the package ships."""
    return {p.name for p in exported.SHIPPED_FOLDER.glob("*.jaxexport")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mauav.generalist.shipped_programs", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--check", action="store_true", help="only say whether the shipped programs are current"
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="mauav-programs-") as tmp:
        programs = traced_programs(Path(tmp))
    have = shipped()
    if args.check:
        if set(programs) == have:
            print(f"the {len(have)} shipped programs are current ({SHAPES})")
            return 0
        print(
            f"the shipped programs are not current: {len(set(programs) - have)} missing, "
            f"{len(have - set(programs))} stale; run python -m mauav.generalist.shipped_programs"
        )
        return 1
    folder = exported.SHIPPED_FOLDER
    for name in have - set(programs):
        (folder / name).unlink()
    for name, data in programs.items():
        write_bytes_atomic(folder / name, data)
    print(
        f"{len(programs)} programs in {folder} ({sum(map(len, programs.values())) / 1024:.0f} KiB; {SHAPES})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
