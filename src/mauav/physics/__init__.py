"""Pure JAX physics of the MA-UAV backscatter data-collection system (paper Sec. II).

Every function takes arrays and configuration sections and returns arrays; it
knows nothing of environments or learning (it sits below both). All are jit- and
vmap-safe.
"""

from mauav.physics.backscatter import (
    backscatter_efficiency_db,
    bd_received_power_dbm,
    data_rate_bps,
    meets_sensitivity,
    read_time_s,
    reader_received_power_dbm,
    snr_db,
)
from mauav.physics.channel import (
    free_space_loss_db,
    los_probability,
    mean_path_loss_db,
    power_gain,
)
from mauav.physics.energy import MissionEnergy, mission_energy
from mauav.physics.geometry import (
    azimuth_rad,
    distance_3d_m,
    elevation_rad,
    horizontal_distance_m,
)
from mauav.physics.link import LinkBudget, link_budget
from mauav.physics.propulsion import (
    blade_profile_power_w,
    hover_power_w,
    induced_power_w,
    propulsion_power_w,
)
from mauav.physics.reorientation import reorientation_energy_j, reorientation_time_s, turn_angles_rad

__all__ = [
    "LinkBudget",
    "MissionEnergy",
    "azimuth_rad",
    "backscatter_efficiency_db",
    "bd_received_power_dbm",
    "blade_profile_power_w",
    "data_rate_bps",
    "distance_3d_m",
    "elevation_rad",
    "free_space_loss_db",
    "horizontal_distance_m",
    "hover_power_w",
    "induced_power_w",
    "link_budget",
    "los_probability",
    "mean_path_loss_db",
    "meets_sensitivity",
    "mission_energy",
    "power_gain",
    "propulsion_power_w",
    "read_time_s",
    "reader_received_power_dbm",
    "reorientation_energy_j",
    "reorientation_time_s",
    "snr_db",
    "turn_angles_rad",
]
