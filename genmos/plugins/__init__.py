"""Plugins: robot drivers, detectors and priors found through the ``genmos`` entry-point group.

- :mod:`genmos.plugins.interfaces`: the ABCs a plugin implements.
- :mod:`genmos.plugins.hookspecs`: the hooks a plugin module implements (with :data:`hookimpl`).
- :mod:`genmos.plugins.manager`: discovery, validation, conflicts and look-up by name.
- :mod:`genmos.plugins.builtin`: the built-in priors, registered like any third-party plugin.
"""

from genmos.plugins.hookspecs import hookimpl

__all__ = ["hookimpl"]
