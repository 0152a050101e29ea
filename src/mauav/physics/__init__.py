"""Pure JAX physics of the MA-UAV backscatter data-collection system (paper Sec. II).

Every function takes arrays and configuration sections and returns arrays; it
knows nothing of environments or learning (it sits below both). All are jit- and
vmap-safe.
"""

import importlib
from typing import Any

_WHERE = {
    "LinkBudget": "mauav.physics.link",
    "MissionEnergy": "mauav.physics.energy",
    "azimuth_rad": "mauav.physics.geometry",
    "backscatter_efficiency_db": "mauav.physics.backscatter",
    "bd_received_power_dbm": "mauav.physics.backscatter",
    "blade_profile_power_w": "mauav.physics.propulsion",
    "data_rate_bps": "mauav.physics.backscatter",
    "distance_3d_m": "mauav.physics.geometry",
    "elevation_rad": "mauav.physics.geometry",
    "free_space_loss_db": "mauav.physics.channel",
    "horizontal_distance_m": "mauav.physics.geometry",
    "hover_power_w": "mauav.physics.propulsion",
    "induced_power_w": "mauav.physics.propulsion",
    "link_budget": "mauav.physics.link",
    "los_probability": "mauav.physics.channel",
    "mean_path_loss_db": "mauav.physics.channel",
    "meets_sensitivity": "mauav.physics.backscatter",
    "mission_energy": "mauav.physics.energy",
    "power_gain": "mauav.physics.channel",
    "propulsion_power_w": "mauav.physics.propulsion",
    "read_time_s": "mauav.physics.backscatter",
    "reader_received_power_dbm": "mauav.physics.backscatter",
    "reorientation_energy_j": "mauav.physics.reorientation",
    "reorientation_time_s": "mauav.physics.reorientation",
    "snr_db": "mauav.physics.backscatter",
    "turn_angles_rad": "mauav.physics.reorientation",
}


def __getattr__(name: str) -> Any:
    """Import the submodule of ``name`` on first use (importing :mod:`mauav.physics` stays light)."""
    if name not in _WHERE:
        raise AttributeError(f"module 'mauav.physics' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)


__all__ = sorted(_WHERE)
