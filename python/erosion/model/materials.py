"""The material library (data/materials.toml): targets and rigid particles."""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib


@lru_cache(maxsize=1)
def library() -> dict:
    with resources.files("erosion").joinpath("data/materials.toml").open("rb") as fh:
        return tomllib.load(fh)


def target_names() -> list[str]:
    return [k for k, v in library().items() if k != "particles" and isinstance(v, dict)]


def particle_names() -> list[str]:
    return list(library().get("particles", {}))


def target(name: str) -> dict:
    """A target material's table (without its sources)."""
    lib = library()
    if name not in target_names():
        raise KeyError(f"unknown target material {name!r}; known: {', '.join(target_names())}")
    return {k: v for k, v in lib[name].items() if k != "sources"}


def particle_density(name: str) -> float:
    parts = library().get("particles", {})
    if name not in parts:
        raise KeyError(f"unknown particle material {name!r}; known: {', '.join(parts)}")
    return float(parts[name]["rho"])
