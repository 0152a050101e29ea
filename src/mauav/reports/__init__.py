"""Reports: everything drawn or shown from saved data (figures, the mission viewer, statistics).
Nothing here trains or plans."""
