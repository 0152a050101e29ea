import os
import tempfile

import pytest

os.environ.setdefault("JAX_PLATFORMS", "cpu")
# One compilation cache for the whole test session (and the processes it starts): many tests
# compile the same small programs; a fresh directory each session, so nothing stale is reused.
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", tempfile.mkdtemp(prefix="mauav-jax-cache-"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.2")


@pytest.hookimpl(trylast=True)  # after -m deselects: the halves are of what runs
def pytest_collection_modifyitems(config, items):
    """Tests marked ``heavy`` (the long end-to-end ones) go first, alternating between the two halves of
    the collection: pytest-xdist's worksteal scheduler (``pyproject.toml``) gives each of two workers one
    half, so each starts on a heavy test and the short ones fill in and get stolen at the end, instead of
    one worker finishing a long test alone."""
    heavy = [item for item in items if item.get_closest_marker("heavy")]
    if not heavy:
        return
    rest = [item for item in items if not item.get_closest_marker("heavy")]
    first, second = heavy[0::2], heavy[1::2]
    half = len(items) // 2
    items[:] = first + rest[: half - len(first)] + second + rest[half - len(first) :]
