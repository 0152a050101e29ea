"""What a result depends on besides its inputs: the CPU, the libraries that compiled it, the threads.

XLA compiles each program for the CPU it finds (its instruction-set extensions
decide the vector width of reductions and the code of transcendental
functions), so the same program can round differently on two CPUs; a long
training amplifies a last-bit difference into another policy (docs/reproducing.md
"What the numbers depend on" measures it). Every results file and report records
:func:`compute_environment`, so two tables can be compared knowing what differed.
No JAX is needed to call it (the versions are read from the installed packages).
"""

import os
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from mauav.fileio import write_json_atomic

ISA_FLAGS = (
    "sse4_2",
    "avx",
    "avx2",
    "fma",
    "avx512f",
    "avx512bw",
    "avx512vl",
    "avx512_vnni",
    "avx512_bf16",
    "amx_tile",
)
"""The CPU features XLA's CPU backend can compile for (``--xla_cpu_max_isa`` caps them)."""

THREAD_VARIABLES = (
    "XLA_FLAGS",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "JAX_ENABLE_X64",
)
"""Environment variables that change how programs compile or how many threads they use."""


def _cpuinfo() -> tuple[str, list[str]]:
    model = platform.processor() or platform.machine()
    flags: list[str] = []
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and model in ("", platform.machine(), platform.processor()):
                    model = value.strip()
                elif key.strip() in ("flags", "Features") and not flags:
                    flags = value.split()
    except OSError:
        pass
    return model, flags


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def compute_environment() -> dict:
    """The machine and software a result was computed on (JSON-ready): CPU model and its vector
    extensions, usable cores, the versions of Python, NumPy, JAX, jaxlib, ml_dtypes, flax, optax and mauav, and the
    environment variables of :data:`THREAD_VARIABLES` that are set."""
    model, flags = _cpuinfo()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "cpu": model,
        "cpu_isa": [flag for flag in ISA_FLAGS if flag in flags],
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "os": f"{platform.system()} {platform.release()}",
        "python": sys.version.split()[0],
        "versions": {
            p: _version(p) for p in ("mauav", "numpy", "jax", "jaxlib", "ml_dtypes", "flax", "optax")
        },
        "variables": {name: os.environ[name] for name in THREAD_VARIABLES if name in os.environ},
    }


def describe_environment(env: dict) -> str:
    """One line for a report: ``AMD EPYC (avx2, fma), 2 of 2 cores, jax 0.10.2 / jaxlib 0.10.2``."""
    versions = env.get("versions", {})
    isa = ", ".join(env.get("cpu_isa", [])) or "no vector extensions known"
    extra = "".join(f", {k}={v}" for k, v in env.get("variables", {}).items())
    return (
        f"{env.get('cpu', '?')} ({isa}), {env.get('usable_cores', '?')} of {env.get('cores', '?')} cores, "
        f"jax {versions.get('jax')} / jaxlib {versions.get('jaxlib')}, numpy {versions.get('numpy')}, "
        f"Python {env.get('python')}{extra}"
    )


def write_results_file(path: "str | os.PathLike[str]", command: str, **data: Any) -> dict:
    """Write a benchmark's results file (``benchmarks/results/*.json``) atomically: ``data`` with the
    package version, the ``command`` that made it and :func:`compute_environment`, the fields the docs'
    number check (``benchmarks/docs_numbers.py``) and a reader of the file need. Returns the document."""
    environment = compute_environment()
    doc = {
        "mauav_version": environment["versions"]["mauav"],
        "command": command,
        **data,
        "environment": environment,
    }
    write_json_atomic(Path(path), doc)
    return doc
