"""The generalist's weights files: their format, the weights shipped in the package, and a per-process cache.

A weights file is a checkpoint (``mauav.checkpoint``) of the network's
parameters alone, with what made it: the antenna, the network sizes, the
hover-point share, the training hyperparameters and the last evaluation.
``SHIPPED`` names the files shipped with the package for each antenna
(``src/mauav/weights/README.md`` is their model card); an antenna with none
is one :class:`WeightsError` line, never a ``KeyError``.
"""

import dataclasses
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mauav import __version__
from mauav.checkpoint import CheckpointError, load_checkpoint, read_meta, save_checkpoint
from mauav.exported import cached_jit
from mauav.generalist.config import GeneralistConfig
from mauav.generalist.model import Generalist
from mauav.generalist.network import NetConfig
from mauav.physics.antennas import get_antenna

WEIGHTS_KIND = "mauav-generalist-weights"
"""The ``kind`` of a weights file's metadata."""

SHIPPED = {
    "ma": ("generalist-ma.msgpack", "generalist-ma-mixed.msgpack"),
    "fpa": ("generalist-fpa.msgpack",),
}
"""The shipped weights files of each antenna (``src/mauav/weights/README.md``): the MA's two networks,
fine-tunings of one base with the pathwise offset gradient and the turning slope, and with the mixed
(score and pathwise) one without it, are better in different layouts (docs/generalist.md), so planning
uses both (an ensemble)."""

WeightsArg = str | Path | Sequence[str | Path] | None
"""A weights file, several (an ensemble of one antenna), or None: the shipped ones."""


class WeightsError(ValueError):
    """A weights file is missing, corrupt, or of another antenna or network (one-line message)."""


def has_shipped_weights(antenna: str) -> bool:
    """True when the package ships weights for ``antenna``."""
    return get_antenna(antenna).name in SHIPPED


def shipped_weights_paths(antenna: str) -> list[Path]:
    """Where the package's trained weights of ``antenna`` are (the first is its main network)."""
    model = get_antenna(antenna)
    if model.name not in SHIPPED:
        raise WeightsError(
            f"no shipped generalist weights for the {model.label} (shipped: {', '.join(SHIPPED)}); "
            "train some with mauav train-generalist and pass them with --weights"
        )
    folder = resources.files("mauav") / "weights"
    return [Path(str(folder / name)) for name in SHIPPED[model.name]]


def shipped_weights_path(antenna: str) -> Path:
    """Where the package's main network of ``antenna`` is (the first of ``shipped_weights_paths``)."""
    return shipped_weights_paths(antenna)[0]


def weights_files(antenna: str, weights: WeightsArg) -> list[Path]:
    """The files ``weights`` names, in order (None: the shipped ones of ``antenna``)."""
    if weights is None:
        return shipped_weights_paths(antenna)
    if isinstance(weights, (str, Path)):
        return [Path(weights)]
    files = [Path(w) for w in weights]
    if not files:
        raise WeightsError("no weights file given")
    return files


def export_weights(
    path: Path, variables: Any, antenna: str, gcfg: GeneralistConfig, iteration: int, curve: list[dict]
) -> None:
    """Write the network alone (with what made it) to ``path``, atomically."""
    meta = {
        "kind": WEIGHTS_KIND,
        "version": __version__,
        "antenna": get_antenna(antenna).name,
        "net": gcfg.net().to_dict(),
        "radius_share": gcfg.radius_share,
        "generalist": dataclasses.asdict(gcfg),
        "iteration": iteration,
        "curve": curve[-1:],  # the last evaluation row
    }
    save_checkpoint(path, variables, meta)


@dataclasses.dataclass(frozen=True)
class Weights:
    """A loaded generalist: its network sizes, hover-point share, antenna and parameters."""

    net: NetConfig
    radius_share: float
    antenna: str
    variables: Any
    meta: dict[str, Any]


def load_weights(path: str | Path, antenna: str, shipped: bool = False) -> Weights:
    """Load a weights file for ``antenna``; any problem is one :class:`WeightsError` line.

    ``shipped``: a file of the package (``SHIPPED``), read as saved: its structure is the network's
    (``tests/test_generalist.py`` restores each shipped file both ways and compares), so it needs no
    template of the network's parameters (tracing the initialiser for one took about 1.3 s of a first
    ``mauav plan --method policy``)."""
    name = get_antenna(antenna).name
    try:
        meta = read_meta(path)
    except CheckpointError as err:
        raise WeightsError(str(err).replace("checkpoint", "weights file", 1)) from None
    if meta.get("kind") != WEIGHTS_KIND:
        raise WeightsError(f"{str(path)!r} is not a generalist weights file")
    if meta.get("antenna") != name:
        raise WeightsError(
            f"weights file {str(path)!r} is for the {meta.get('antenna')!r} antenna, not {name!r}"
        )
    try:
        net = NetConfig(**meta["net"])
        share = float(meta["radius_share"])
    except (KeyError, TypeError, ValueError):
        raise WeightsError(f"weights file {str(path)!r} has no valid network description") from None
    if shipped:
        try:
            variables, _ = load_checkpoint(path, None)
        except CheckpointError as err:
            raise WeightsError(str(err).replace("checkpoint", "weights file", 1)) from None
        return Weights(net, share, name, variables, meta)
    from mauav.env import DataCollectionEnv

    # the parameters' shapes and dtypes, as zeros on the host: initialising the network for real would
    # compile and run each layer's initialiser, only for the file to replace the values; the shapes come
    # from the initialiser's traced program (kept between processes), which is never compiled
    shapes = _zero_parameters.out_shapes(Generalist(net, DataCollectionEnv(4, name), share))
    template = jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), shapes)
    try:
        variables, _ = load_checkpoint(path, template)
    except CheckpointError as err:
        raise WeightsError(str(err).replace("checkpoint", "weights file", 1)) from None
    return Weights(net, share, name, variables, meta)


@cached_jit(static_argnames=("model",))
def _zero_parameters(model: Generalist) -> Any:
    """The network's parameters as zeros (their shapes and dtypes): one program, kept between processes, whose
    ``out_shapes`` give a weights file's template without tracing the network's initialiser again."""
    return jax.tree.map(jnp.zeros_like, model.init(jax.random.PRNGKey(0)))


_LOADED: dict[tuple[str, str], Weights] = {}


def get_weights(antenna: str, path: str | Path | None = None) -> Weights:
    """The weights in ``path`` (default: the shipped main network of ``antenna``), loaded once per process."""
    file = Path(path) if path is not None else shipped_weights_path(antenna)
    shipped = has_shipped_weights(antenna) and file in shipped_weights_paths(antenna)
    if shipped and not file.is_file():
        raise WeightsError(
            f"no shipped generalist weights for the {get_antenna(antenna).label} ({file} is missing)"
        )
    key = (str(file.resolve()), get_antenna(antenna).name)
    if key not in _LOADED:
        _LOADED[key] = load_weights(file, antenna, shipped=shipped)
    return _LOADED[key]
