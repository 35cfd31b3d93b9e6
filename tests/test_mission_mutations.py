"""Seeded mutations of the shipped missions (missions/*.yaml): every mutated file gets a clean
MissionError (bounded messages) or validates, never another exception; validation only (the
schema, the plugin and file checks of ``genmos validate``, the plausibility warnings).

Mutations: on the data (type swaps, deletions, huge / NaN / inf / negative / zero numbers,
unicode strings and keys, empty containers, paths with NUL bytes) and on the text (aliases and
a billion laughs, deep nesting, duplicate keys, bytes that are not UTF-8, truncation, stray
characters). Seed ``s`` picks the mission, the kind and the place, so a failure names its seed.
"""

from __future__ import annotations

import math
import random
import re
from pathlib import Path

import pytest
import yaml

from genmos.mission.build import check_mission, resolve_paths
from genmos.mission.plausibility import warnings_for
from genmos.mission.schema import MAX_MESSAGE, MissionError, load_mission
from genmos.plugins.manager import default_registry

MISSIONS = sorted((Path(__file__).parents[1] / "missions").glob("*.yaml"))
N_MUTATIONS = int(__import__("os").environ.get("GENMOS_MUTATIONS", 300))
ODD_VALUES = [
    None, True, False, 0, -1, -1e9, 1e308, -1e308, math.inf, -math.inf, math.nan, 10**30,
    -(10**30), 2**63, 0.5, "", "x", "ü∂ƒ©˙∆", "\u202e\u0000", "../../etc", "/etc/passwd",
    "a\x00b", [], {}, [1], [1, 2, 3], [math.nan] * 3, [1e308] * 3, {"a": 1}, "robot", "none",
    "random", "9" * 300,
]  # fmt: skip


def _paths(data, prefix=()):
    """Every (path, value) of a nested mapping / list."""
    yield prefix, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, (*prefix, i))


def _set(data, path, value):
    node = data
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _delete(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]


def mutate_data(data: dict, rng: random.Random) -> tuple[dict, str]:
    paths = [p for p, _ in _paths(data) if p]
    path = rng.choice(paths)
    kind = rng.choice(["swap", "swap", "swap", "delete", "unicode-key", "scale", "wrap"])
    if kind == "delete":
        _delete(data, path)
    elif kind == "unicode-key":
        node = data
        for p in path[:-1]:
            node = node[p]
        if isinstance(node, dict):
            node[rng.choice(["ключ", "é", "\t", "1", "targets ", "robot\u200b"])] = node.pop(
                path[-1]
            )
    elif kind == "scale":
        _, value = next((p, v) for p, v in _paths(data) if p == path)
        if isinstance(value, int | float) and not isinstance(value, bool):
            _set(data, path, value * rng.choice([-1, 0, 1e6, 1e-9, 1e300]))
        else:
            _set(data, path, rng.choice(ODD_VALUES))
    elif kind == "wrap":
        _, value = next((p, v) for p, v in _paths(data) if p == path)
        _set(data, path, rng.choice([[value], {"value": value}, [value, value]]))
    else:
        _set(data, path, rng.choice(ODD_VALUES))
    return data, f"{kind} {'.'.join(map(str, path))}"


def _laughs(levels: int) -> str:
    text = 'l0: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for i in range(1, levels):
        text += f"l{i}: &l{i} [" + ",".join([f"*l{i - 1}"] * 9) + "]\n"
    return text


def mutate_text(text: str, rng: random.Random) -> tuple[bytes, str]:
    kind = rng.choice(
        ["laughs", "alias", "deep", "duplicate", "latin1", "bytes", "truncate", "stray", "tabs"]
    )
    lines = text.splitlines(keepends=True)
    if kind == "laughs":
        out = _laughs(rng.randint(3, 10)) + text
    elif kind == "alias":
        out = text + "extra: &e {a: 1}\nmore: *e\n" + rng.choice(["", "self: &s [*s]\n"])
    elif kind == "deep":
        n = rng.choice([70, 200, 1000, 5000])
        out = text + "deep: " + "[" * n + "]" * n + "\n"
    elif kind == "duplicate":
        tops = [ln for ln in lines if ln[:1].isalpha() and ":" in ln]
        out = text + rng.choice(tops)
    elif kind == "latin1":
        out = text.replace("name:", "name: caf\xe9 #", 1)
        return out.encode("latin-1", "replace"), kind
    elif kind == "bytes":
        data = bytearray(text.encode())
        for _ in range(rng.randint(1, 5)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data), kind
    elif kind == "truncate":
        out = text[: rng.randrange(len(text))]
    elif kind == "stray":
        i = rng.randrange(len(text))
        out = (
            text[:i]
            + rng.choice(["{", "]", ": :", "&", "*x", "!!python/name:os.system", "%"])
            + text[i:]
        )
    else:
        out = text.replace("  ", "\t", rng.randint(1, 3))
    return out.encode("utf-8", "surrogatepass"), kind


@pytest.fixture(scope="module")
def registry():
    return default_registry()


def validate(path: Path, registry) -> str:
    """What ``genmos validate`` does; 'ok' or 'error' (MissionError), anything else escapes."""
    try:
        mission = resolve_paths(load_mission(path), path.parent)
        problems = check_mission(mission, registry)
        if problems:
            raise MissionError(problems, path.name)
        warnings_for(mission)
    except MissionError as exc:
        assert exc.errors and all(len(e) <= 4 * MAX_MESSAGE for e in exc.errors)
        assert len(str(exc)) < 20_000
        return "error"
    return "ok"


def test_mutated_missions_never_crash_validation(tmp_path, registry):
    assert len(MISSIONS) >= 3
    originals = {p: p.read_text() for p in MISSIONS}
    for p in MISSIONS:  # the shipped missions validate
        assert validate(p, registry) == "ok", p
    outcomes = {"ok": 0, "error": 0}
    kinds: dict[str, int] = {}
    for seed in range(N_MUTATIONS):
        rng = random.Random(seed)
        source = rng.choice(MISSIONS)
        text = originals[source]
        if rng.random() < 0.6:
            data, what = mutate_data(yaml.safe_load(text), rng)
            for _ in range(rng.choice([0, 0, 1, 2])):
                data, more = mutate_data(data, rng)
                what += " + " + more
            payload = yaml.safe_dump(data, allow_unicode=True, sort_keys=False).encode()
        else:
            payload, what = mutate_text(text, rng)
        path = tmp_path / f"{seed}.yaml"
        path.write_bytes(payload)
        try:
            outcome = validate(path, registry)
        except Exception as exc:  # noqa: BLE001 - the point of the test
            pytest.fail(f"seed {seed} ({source.name}: {what}): {type(exc).__name__}: {exc}")
        outcomes[outcome] += 1
        kinds[what.split()[0]] = kinds.get(what.split()[0], 0) + 1
    print(f"\n{N_MUTATIONS} mutations: {outcomes}; kinds: {dict(sorted(kinds.items()))}")
    assert outcomes["error"] > N_MUTATIONS // 2 and outcomes["ok"] > 0


@pytest.mark.parametrize(
    "field, value",
    [
        ("area.point_cloud", "9" * 300),  # a file name longer than the system allows
        ("area.point_cloud", "a\x00b.npy"),
        ("targets[0].prior.params.path", "a\x00b.npy"),
    ],
)
def test_paths_the_system_cannot_use_are_mission_errors(tmp_path, registry, field, value):
    """Found by the mutations: Path.resolve raised OSError (name too long) / ValueError (NUL)."""
    data = yaml.safe_load(MISSIONS[0].read_text())
    if field == "area.point_cloud":
        data.setdefault("area", {})["point_cloud"] = value
    else:
        data["targets"][0]["prior"] = {"name": "from-file", "params": {"path": value}}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True))
    with pytest.raises(MissionError) as e:
        mission = resolve_paths(load_mission(path), tmp_path)
        raise MissionError(check_mission(mission, registry))
    assert re.search(rf"{re.escape(field)}: .*(NUL byte|not a usable path)", str(e.value))
