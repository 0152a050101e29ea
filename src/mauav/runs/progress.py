"""The progress bar of a training run."""

import numpy as np


class Progress:
    """tqdm progress bar with steps/s, ETA, recent return and mission time (silent if disabled)."""

    def __init__(self, total: int, initial: int, enabled: bool, desc: str) -> None:
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(
                total=total, initial=initial, unit="step", unit_scale=True, desc=desc, dynamic_ncols=True
            )

    def update(self, steps: int, rows: list[dict]) -> None:
        if self.bar is None:
            return
        recent = [r for r in rows[-max(1, len(rows) // 4) :] if r["mean_return"] is not None]
        if recent:
            ret = np.mean([r["mean_return"] for r in recent])
            mt = np.mean([r["mean_mission_time_s"] for r in recent])
            full = np.mean([r["all_read_fraction"] for r in recent])
            self.bar.set_postfix_str(f"return {ret:.0f}, mission {mt:.1f} s, all read {full:.0%}")
        self.bar.update(steps)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
