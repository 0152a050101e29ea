"""The generalist's shipped programs (``mauav.generalist.shipped_programs``): what is shipped is the
generalist's, and (slow) exactly what the current code traces for the shipped shapes."""

import subprocess
import sys

import pytest

from mauav import exported
from mauav.generalist import shipped_programs


def test_only_the_generalist_s_programs_are_shipped():
    names = shipped_programs.generalist_names()
    assert {"decode_batch", "_repointed", "_placed_rollouts"} <= names
    assert "_physical_episodes" not in names  # the env's flight: the planner's too, not shipped
    shipped = shipped_programs.shipped()
    assert shipped, f"no programs in {exported.SHIPPED_FOLDER}"
    assert all(name.endswith(".jaxexport") and name.rsplit("-", 1)[0] in names for name in shipped)


@pytest.mark.slow
def test_the_shipped_programs_are_those_of_the_current_code():
    """Fails after an edit of the fingerprinted code (or a library update) until the programs are made again
    with ``python -m mauav.generalist.shipped_programs``; a stale program is never used, it only costs a first
    call its tracing."""
    done = subprocess.run(
        [sys.executable, "-m", "mauav.generalist.shipped_programs", "--check"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
