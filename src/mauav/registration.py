"""The package's one place for process-wide registrations: Gymnasium ids of the antenna models.

``import mauav`` calls :func:`register_builtin_gym_ids` once, on purpose (Gymnasium finds an id
only once it is registered); :func:`mauav.physics.antennas.register_antenna` calls
:func:`register_gym_id` for an antenna added later. Registering is light: an id's entry point is a
string, so nothing of JAX or the environment is imported until ``gymnasium.make`` builds one.
"""

BUILTIN_GYM_IDS = {"ma": "mauav/MAUAV-MA-v0", "fpa": "mauav/MAUAV-FPA-v0"}
"""The Gymnasium ids of the built-in antennas; ``register_antenna`` adds one for every other antenna."""


def gym_id(antenna: str, label: str) -> str:
    """The Gymnasium id of antenna ``antenna`` (display label ``label``)."""
    return BUILTIN_GYM_IDS.get(antenna, f"mauav/MAUAV-{label}-v0")


def register_gym_id(antenna: str, env_id: str) -> None:
    """Register the Gymnasium id ``env_id`` of antenna ``antenna`` (lazily: nothing heavy is imported)."""
    import gymnasium

    if env_id not in gymnasium.registry:
        gymnasium.register(id=env_id, entry_point="mauav.env.gym:GymnasiumEnv", kwargs={"antenna": antenna})


def register_builtin_gym_ids() -> None:
    """Register the ids of the built-in antennas (called by ``import mauav``)."""
    for antenna, env_id in BUILTIN_GYM_IDS.items():
        register_gym_id(antenna, env_id)
