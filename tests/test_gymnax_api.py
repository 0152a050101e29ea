"""mauav imports gymnax's environment API alone (``env.gymnax_api``), and gymnax still works whole after it,
before it, or without mauav."""

import subprocess
import sys
import textwrap

import pytest

CHECKS = textwrap.dedent(
    """
    import gymnax
    import gymnax.environments.environment as E
    from mauav.env import DataCollectionEnv
    env, params = gymnax.make("CartPole-v1")
    assert isinstance(env, E.Environment) and issubclass(DataCollectionEnv, E.Environment)
    assert gymnax.environments.CartPole is type(env) and "CartPole-v1" in gymnax.registered_envs
    print("ok")
    """
)


@pytest.mark.parametrize(
    "first",
    [
        "import mauav.env",
        "import gymnax",
        "import gymnax.registration",
        "from gymnax.environments import spaces",
    ],
)
def test_gymnax_works_whatever_is_imported_first(first):
    done = subprocess.run([sys.executable, "-c", first + "\n" + CHECKS], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "ok"


def test_mauav_does_not_import_gymnax_environments():
    script = "import sys, mauav.env; print(sorted(m for m in sys.modules if m.startswith('gymnax')))"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == str(
        ["gymnax", "gymnax.environments", "gymnax.environments.environment", "gymnax.environments.spaces"]
    )
