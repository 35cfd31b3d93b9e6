"""The mission file schema (pydantic v2): the agent sections (:mod:`genmos.spec`) plus the robot,
the detector, the budget and where the agent runs; reading mission files.

A mission file is YAML; :func:`load_mission` reads and validates it and raises
:class:`MissionError` listing every problem as ``path: what is wrong; the fix``, with the line
number where the file has one (the messages are :mod:`genmos.spec`'s).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, BeforeValidator, Field, model_validator

from genmos import yamlio
from genmos.sections import (  # noqa: F401 - the value types, re-exported for their users
    FieldProblem,
    IntRange2,
    Range2,
    Size3,
    Vec3,
    check_pow2,
    finite_numbers,
)
from genmos.spec import (  # noqa: F401 - the agent sections and messages, re-exported
    MAX_MESSAGE,
    NAME_PATTERN,
    AgentSpec,
    Area,
    Bounds,
    DetectorQuality,
    Graph2D,
    Hierarchical,
    MissionError,
    Planner,
    PriorSpec,
    Search,
    SpecSection,
    Target,
    ViewGraph,
    _line_of,  # noqa: F401 - for the world files' messages (genmos.sim)
    _unwrap_model,
    format_loc,
    validation_messages,
)
from genmos.spec import parse as _parse

# the names other schemas (genmos.sim.worldfile) build on, as they were called here
_numbers = finite_numbers
_Section = SpecSection


class Plugin(SpecSection):
    plugin: str = Field(
        pattern=NAME_PATTERN, description="name of an installed plugin (see 'genmos plugins')"
    )
    params: dict[str, Any] = Field(
        default_factory=dict, description="passed to the plugin's factory as is"
    )


class Robot(Plugin):
    call_timeout_s: float = Field(
        120.0,
        gt=0,
        description="a driver call (connect, point_cloud, capture) that takes longer fails the mission (s)",
    )


class Budget(SpecSection):
    time_s: float = Field(
        180.0,
        gt=0,
        description="search time: planning + belief updates + observing + robot moves (s)",
    )
    steps: int = Field(100, ge=1, description="plan-act-observe steps")
    move_retries: int = Field(2, ge=0, description="retries of a failed or timed-out move")
    move_timeout_s: float = Field(60.0, gt=0, description="time allowed for one move (s)")


def _address(value: Any) -> Any:
    if value is None:
        return None
    m = re.fullmatch(r"(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.\-]+):(\d{1,5})", str(value))
    if not m or not 0 < int(m.group(2)) < 65536:
        raise ValueError(f"expected host:port, e.g. 127.0.0.1:50051, got {value!r}")
    return str(value)


class ServerAuth(SpecSection):
    """How ``genmos run`` proves itself to a ``server:`` started with TLS and/or tokens (the
    options of ``genmos serve``; paths are relative to the mission file)."""

    tls_ca: str | None = Field(None, description="CA file that signed the server's certificate")
    tls_cert: str | None = Field(None, description="this client's certificate (mutual TLS)")
    tls_key: str | None = Field(None, description="the private key of tls_cert")
    token_file: str | None = Field(None, description="file with the bearer token")

    @model_validator(mode="after")
    def _pair(self) -> ServerAuth:
        if (self.tls_cert is None) != (self.tls_key is None):
            raise FieldProblem(("tls_cert",), "give tls_cert and tls_key together")
        return self


class Mission(AgentSpec):
    """A whole mission file."""

    name: str = Field("mission", description="a name for the mission (reports, logs)")
    robot: Robot = Field(description="the robot driver plugin and its params")
    detector: Plugin = Field(description="the detector plugin and its params")
    budget: Budget = Field(default_factory=Budget, description="when to stop")
    output: str | None = Field(
        None, description="report folder; default: reports/<name> (overridden by --report)"
    )
    server: Annotated[str | None, BeforeValidator(_address)] = Field(
        None, description="host:port of a genmos server to run the agent on (remote mode)"
    )
    server_auth: ServerAuth | None = Field(
        None, description="TLS files and token file for server: (remote mode)"
    )
    record: Annotated[bool, Field(strict=True)] = Field(
        True,
        description="write search.rrd, the rerun recording of the run, into the report folder "
        "(view it with: genmos show REPORT_DIR); false, or genmos run --no-record, to skip it",
    )
    look_first: Annotated[bool, Field(strict=True)] = Field(
        False,
        description="capture, detect and update once from the start pose before the first "
        "plan (a detector that sees beyond the depth range can tell where to search first)",
    )


def parse(data: Any, model: type[BaseModel] = Mission, **where: Any) -> BaseModel:
    """:func:`genmos.spec.parse` (``node``, ``filename``), by default of a whole mission."""
    return _parse(data, model, **where)


def read_yaml(text: str | bytes, filename: str | None = None) -> tuple[Any, yaml.Node | None]:
    """Parse YAML with :func:`genmos.yamlio.load` (safe, bounded, no duplicate keys); returns
    the data and the node tree (for line numbers). Raises :class:`MissionError`."""
    try:
        return yamlio.load(text, filename or "<text>")
    except yamlio.YamlError as exc:
        raise MissionError([str(exc)], filename) from None


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; raises :class:`MissionError`."""
    path = Path(path)
    data, node = yamlio.load_file(path, kind="mission", error=MissionError)
    return parse(data, Mission, node=node, filename=path.name)
