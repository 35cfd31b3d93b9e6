"""Plugin discovery and look-up: entry points -> pluggy -> a registry of named factories.

:func:`discover` loads every entry point of the ``genmos`` group (the built-in plugins are
entry points too), registers each with a pluggy manager, checks the hooks, calls them once and
keeps the result as a :class:`PluginRegistry`: for each kind (robot, detector, prior) a map from
name to :class:`PluginInfo` (factory, plugin, distribution, version).

Problems are reported with the distribution to blame and the fix:

- a broken entry point (its import fails) is kept in :attr:`PluginRegistry.broken` and shown
  whenever a look-up fails, or raised at once with ``strict=True``;
- two plugins claiming one name: :class:`PluginConflictError` naming both distributions when
  that name is used (or at once with ``strict=True``);
- an unknown name: :class:`UnknownPluginError` listing what is installed.
"""

from __future__ import annotations

import functools
import importlib.metadata
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import pluggy

from genmos.plugins import hookspecs
from genmos.plugins.interfaces import Detector, Prior, RobotDriver

ENTRY_POINT_GROUP = "genmos"
DIRECT = "(registered directly)"  # distribution shown for plugins registered without an entry point


@dataclass(frozen=True)
class Kind:
    """One kind of plugin object: the hook that lists them and what they must be."""

    key: str  # "robot" | "detector" | "prior"
    hook: str
    noun: str
    base: type


KINDS: dict[str, Kind] = {
    "robot": Kind("robot", "genmos_robot_drivers", "robot driver", RobotDriver),
    "detector": Kind("detector", "genmos_detectors", "detector", Detector),
    "prior": Kind("prior", "genmos_priors", "prior", Prior),
}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")


class PluginError(RuntimeError):
    """Base class of plugin problems; the message names the distribution and the fix."""


class PluginLoadError(PluginError):
    """An entry point failed to import, or a plugin's hooks are invalid."""


class PluginConflictError(PluginError):
    """Two plugins provide the same name for one kind."""


class UnknownPluginError(PluginError, LookupError):
    """No installed plugin provides the requested name."""


@dataclass(frozen=True)
class Source:
    """Where a registered plugin comes from."""

    plugin: str  # pluggy plugin name
    distribution: str = DIRECT
    version: str = ""

    def describe(self) -> str:
        dist = self.distribution if not self.version else f"{self.distribution} {self.version}"
        return f"plugin {self.plugin!r} from distribution {dist}"


@dataclass(frozen=True)
class PluginInfo:
    """A named factory of one kind, and the plugin that provides it."""

    name: str
    kind: str
    factory: Callable[[dict], Any]
    source: Source

    def as_dict(self) -> dict[str, str]:
        return {
            "name": self.name,
            "kind": self.kind,
            "plugin": self.source.plugin,
            "distribution": self.source.distribution,
            "version": self.source.version,
        }


@dataclass(frozen=True)
class BrokenPlugin:
    """An entry point that could not be loaded."""

    entry_point: str
    source: Source
    error: str

    def describe(self) -> str:
        return (
            f"entry point {self.entry_point!r} of distribution {_dist(self.source)}: {self.error}"
        )


def _dist(source: Source) -> str:
    return source.distribution if not source.version else f"{source.distribution} {source.version}"


class GenmosPluginManager(pluggy.PluginManager):
    """A pluggy manager that treats every ``genmos_*`` function as a hook implementation,
    marked or not, so a misspelt hook is caught by :meth:`check_pending` instead of ignored."""

    def __init__(self):
        super().__init__(hookspecs.PROJECT)
        self.add_hookspecs(hookspecs)

    def parse_hookimpl_opts(self, plugin, name: str):
        opts = super().parse_hookimpl_opts(plugin, name)
        if opts is None and name.startswith("genmos_") and callable(getattr(plugin, name, None)):
            return {}
        return opts


@dataclass
class PluginRegistry:
    """Named factories of every kind, with where they come from; see the module docstring."""

    entries: dict[str, dict[str, PluginInfo]] = field(
        default_factory=lambda: {k: {} for k in KINDS}
    )
    conflicts: dict[tuple[str, str], list[Source]] = field(default_factory=dict)
    broken: list[BrokenPlugin] = field(default_factory=list)

    def all(self) -> list[PluginInfo]:
        """Every provided name, sorted by kind then name."""
        return [self.entries[k][n] for k in KINDS for n in sorted(self.entries[k])]

    def names(self, kind: str) -> list[str]:
        return sorted(self.entries[_kind(kind).key])

    def get(self, kind: str, name: str) -> PluginInfo:
        """The plugin providing ``name`` of ``kind``; raises a clear :class:`PluginError`."""
        k = _kind(kind)
        if (k.key, name) in self.conflicts:
            raise PluginConflictError(_conflict_message(k, name, self.conflicts[(k.key, name)]))
        info = self.entries[k.key].get(name)
        if info is None:
            raise UnknownPluginError(self._unknown_message(k, name))
        return info

    def create(self, kind: str, name: str, params: Mapping[str, Any] | None = None) -> Any:
        """Call the factory of ``name`` with ``params`` and check what it returns."""
        k = _kind(kind)
        info = self.get(kind, name)
        obj = info.factory(dict(params or {}))
        if not isinstance(obj, k.base):
            raise PluginLoadError(
                f"the {k.noun} factory {name!r} of {info.source.describe()} returned "
                f"{type(obj).__name__}, not a {k.base.__module__}.{k.base.__name__}; "
                "fix the plugin (its factory must return an instance of that class)"
            )
        return obj

    def robot_driver(self, name: str, params: Mapping[str, Any] | None = None) -> RobotDriver:
        return self.create("robot", name, params)

    def detector(self, name: str, params: Mapping[str, Any] | None = None) -> Detector:
        return self.create("detector", name, params)

    def prior(self, name: str, params: Mapping[str, Any] | None = None) -> Prior:
        return self.create("prior", name, params)

    def _unknown_message(self, k: Kind, name: str) -> str:
        installed = self.entries[k.key]
        if installed:
            listing = ", ".join(f"{n} ({_dist(i.source)})" for n, i in sorted(installed.items()))
        else:
            listing = "none"
        msg = (
            f"no {k.noun} named {name!r} is installed; installed {k.noun}s: {listing}. "
            f"Fix the name, or install the distribution that provides it (see 'genmos plugins')"
        )
        if self.broken:
            msg += "; these plugins failed to load: " + "; ".join(b.describe() for b in self.broken)
        return msg


def _kind(kind: str) -> Kind:
    try:
        return KINDS[kind]
    except KeyError:
        raise ValueError(f"plugin kind must be one of {sorted(KINDS)}, got {kind!r}") from None


def _conflict_message(k: Kind, name: str, sources: list[Source]) -> str:
    who = " and ".join(s.describe() for s in sources)
    return (
        f"two plugins provide the {k.noun} {name!r}: {who}. Uninstall one of these "
        "distributions (pip uninstall NAME), or ask its author to rename the plugin"
    )


def entry_point_source(ep: importlib.metadata.EntryPoint) -> Source:
    dist = getattr(ep, "dist", None)
    name = (dist.metadata["Name"] if dist is not None else None) or "(unknown distribution)"
    version = dist.version if dist is not None else ""
    return Source(plugin=f"{name}:{ep.name}", distribution=name, version=version or "")


def load_entry_points(
    pm: pluggy.PluginManager, group: str = ENTRY_POINT_GROUP
) -> tuple[dict[str, Source], list[BrokenPlugin]]:
    """Import and register every entry point of ``group``; failures are returned, not raised."""
    sources: dict[str, Source] = {}
    broken: list[BrokenPlugin] = []
    seen: set[tuple[str, str]] = set()
    for ep in sorted(importlib.metadata.entry_points(group=group), key=lambda e: e.name):
        source = entry_point_source(ep)
        if (source.distribution, ep.name) in seen:  # the same dist found twice on sys.path
            continue
        seen.add((source.distribution, ep.name))
        try:
            plugin = ep.load()
        except Exception as exc:  # any import-time error of third-party code: report, go on
            broken.append(
                BrokenPlugin(
                    ep.name, source, f"import of {ep.value!r} failed: {type(exc).__name__}: {exc}"
                )
            )
            continue
        if pm.is_registered(plugin):
            continue
        try:
            pm.register(plugin, name=source.plugin)
        except pluggy.PluginValidationError as exc:
            broken.append(BrokenPlugin(ep.name, source, f"invalid hook implementation: {exc}"))
            continue
        sources[source.plugin] = source
    return sources, broken


def check_hooks(pm: pluggy.PluginManager, sources: Mapping[str, Source]) -> list[BrokenPlugin]:
    """Plugins implementing a ``genmos_*`` hook that does not exist (typically a typo).

    The offending plugins are unregistered so that the rest still works.
    """
    known = sorted(name for name in dir(hookspecs) if name.startswith("genmos_"))
    bad: list[BrokenPlugin] = []
    for name, caller in list(pm.hook.__dict__.items()):
        if not name.startswith("genmos_") or caller.spec is not None:
            continue
        for impl in caller.get_hookimpls():
            source = sources.get(impl.plugin_name, Source(impl.plugin_name))
            bad.append(
                BrokenPlugin(
                    impl.plugin_name,
                    source,
                    f"implements unknown hook {name!r}; known genmos hooks: {', '.join(known)}",
                )
            )
    for b in bad:
        if pm.has_plugin(b.entry_point):
            pm.unregister(name=b.entry_point)
    return bad


def collect(
    pm: pluggy.PluginManager, sources: Mapping[str, Source], broken: Iterable[BrokenPlugin] = ()
) -> PluginRegistry:
    """Call every hook implementation once and build the registry (validating the results)."""
    registry = PluginRegistry(broken=list(broken))
    claims: dict[tuple[str, str], list[PluginInfo]] = {}
    for k in KINDS.values():
        caller = getattr(pm.hook, k.hook)
        # Call implementations one by one (not through the hook) to know who provides what.
        for impl in caller.get_hookimpls():  # registration order
            source = sources.get(impl.plugin_name, Source(impl.plugin_name))
            try:
                provided = impl.function()
            except Exception as exc:
                registry.broken.append(
                    BrokenPlugin(
                        impl.plugin_name, source, f"{k.hook}() raised {type(exc).__name__}: {exc}"
                    )
                )
                continue
            problem = _check_provided(provided)
            if problem:
                registry.broken.append(
                    BrokenPlugin(impl.plugin_name, source, f"{k.hook}() {problem}; fix the plugin")
                )
                continue
            for name, factory in (provided or {}).items():
                claims.setdefault((k.key, name), []).append(
                    PluginInfo(name, k.key, factory, source)
                )
    for (kind, name), infos in claims.items():
        if len(infos) > 1:
            registry.conflicts[(kind, name)] = [i.source for i in infos]
        else:
            registry.entries[kind][name] = infos[0]
    return registry


def _check_provided(provided: Any) -> str | None:
    if provided is None:
        return None  # "nothing of this kind"
    if not isinstance(provided, Mapping):
        return f"must return a dict of name -> factory, got {type(provided).__name__}"
    for name, factory in provided.items():
        if not isinstance(name, str) or not _NAME.match(name):
            return f"returned an invalid name {name!r} (letters, digits, '_', '-', '.'; not starting with a symbol)"
        if not callable(factory):
            return f"returned a non-callable factory for {name!r} ({type(factory).__name__})"
    return None


def discover(
    *,
    entry_points: bool = True,
    plugins: Iterable[Any] = (),
    group: str = ENTRY_POINT_GROUP,
    strict: bool = False,
) -> PluginRegistry:
    """Build a registry from the installed entry points and/or plugin objects given directly.

    Args:
        entry_points: load the entry points of ``group`` (False: only ``plugins``).
        plugins: extra plugin modules/objects (tests, scripts); shown as "(registered directly)".
        strict: raise at once on a broken plugin or a name conflict instead of at look-up.
    """
    pm = GenmosPluginManager()
    sources: dict[str, Source] = {}
    broken: list[BrokenPlugin] = []
    if entry_points:
        sources, broken = load_entry_points(pm, group)
    for plugin in plugins:
        if pm.is_registered(plugin):
            continue
        name = getattr(plugin, "__name__", None) or f"{type(plugin).__name__}@{id(plugin):x}"
        try:
            pm.register(plugin, name=name)
        except pluggy.PluginValidationError as exc:
            broken.append(BrokenPlugin(name, Source(name), f"invalid hook implementation: {exc}"))
    broken += check_hooks(pm, sources)
    registry = collect(pm, sources, broken)
    if strict and registry.broken:
        raise PluginLoadError("; ".join(b.describe() for b in registry.broken))
    if strict and registry.conflicts:
        (kind, name), srcs = next(iter(registry.conflicts.items()))
        raise PluginConflictError(_conflict_message(KINDS[kind], name, srcs))
    return registry


@functools.cache
def default_registry() -> PluginRegistry:
    """The registry of the installed plugins, built once per process."""
    return discover()


def create_prior(name: str, params: Mapping[str, Any] | None = None) -> Prior:
    """A prior by name from the installed plugins (for agents resolving ``TargetSpec.prior``)."""
    return default_registry().prior(name, params)
