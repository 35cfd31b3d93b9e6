"""What is installed: genmos's version, Python's, and those of the libraries it stands on.

``genmos --version`` prints :func:`version_text`; a bug report with it says which numpy,
numba, open3d, pomdp-py, grpcio, protobuf and pybullet the search ran on.
"""

from __future__ import annotations

import platform
from importlib import metadata

import genmos

# Distribution names; a tuple lists alternatives that install the same module (first found wins).
KEY_DEPENDENCIES: tuple[str | tuple[str, ...], ...] = (
    "numpy",
    "numba",
    ("open3d-cpu", "open3d"),
    "pomdp-py",
    "grpcio",
    "protobuf",
    "pybullet",
    "pydantic",
    "py-trees",
)


def _installed(names: str | tuple[str, ...]) -> tuple[str, str | None]:
    for name in (names,) if isinstance(names, str) else names:
        try:
            return name, metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return (names if isinstance(names, str) else names[-1]), None


def versions() -> dict[str, str | None]:
    """``{"genmos": ..., "python": ..., dist: version or None (not installed)}``."""
    out: dict[str, str | None] = {
        "genmos": genmos.__version__,
        "python": platform.python_version(),
    }
    for names in KEY_DEPENDENCIES:
        name, version = _installed(names)
        out[name] = version
    return out


def plugin_distributions() -> dict[str, str]:
    """``{distribution: version}`` of every installed distribution with a ``genmos`` entry point
    (genmos itself included: its built-in plugins are registered the same way)."""
    out: dict[str, str] = {}
    for ep in metadata.entry_points(group="genmos"):
        dist = getattr(ep, "dist", None)
        if dist is not None:
            out[dist.metadata["Name"]] = dist.version
    return dict(sorted(out.items()))


def version_text() -> str:
    """``genmos 0.1.0 (Python 3.11.7 on Linux x86_64)``, one ``  dist version`` line per key
    library, and the installed plugin distributions."""
    v = versions()
    head = f"genmos {v.pop('genmos')} (Python {v.pop('python')} on {platform.system()} {platform.machine()})"
    width = max(map(len, v))
    lines = [f"  {name:<{width}}  {version or 'not installed'}" for name, version in v.items()]
    plugins = plugin_distributions()
    plugins.pop("genmos", None)
    listed = ", ".join(f"{name} {version}" for name, version in plugins.items()) or "none"
    return "\n".join([head, *lines, f"plugins: {listed}"])
