"""The safe YAML reader (genmos.yamlio) and the paths that use it: ``genmos validate``, the
server's CreateAgent config bytes, ``agent_config_from_yaml``; bounded error quotes."""

from __future__ import annotations

import contextlib
import resource
import time
import tracemalloc

import pytest

from genmos import cli, yamlio
from genmos.mission.build import agent_config_from_yaml
from genmos.mission.schema import MissionError, parse, read_yaml
from genmos.server.agents import load_yaml_mapping


def laughs(levels: int = 9, width: int = 9) -> str:
    """A "billion laughs": ``levels`` lists of ``width`` aliases of the one before."""
    text = 'l0: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for i in range(1, levels):
        text += f"l{i}: &l{i} [" + ",".join([f"*l{i - 1}"] * width) + "]\n"
    return text + f"targets: *l{levels - 1}\n"


def _vm_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize")


@contextlib.contextmanager
def bounded(mb: float = 30.0, seconds: float = 2.0):
    """Fail if the block allocates more than ``mb`` (Python heap peak) or takes longer than
    ``seconds``; an address-space limit turns a regression into a MemoryError, not a dead host."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (_vm_bytes() + (1 << 30), hard))
    tracemalloc.start()
    t0 = time.monotonic()
    try:
        yield
    finally:
        elapsed = time.monotonic() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    assert peak < mb * 1e6, f"peak {peak / 1e6:.1f} MB"
    assert elapsed < seconds, f"{elapsed:.2f} s"


def test_billion_laughs_is_refused_quickly_everywhere(tmp_path, capsys):
    bomb = laughs()
    assert 400 < len(bomb.encode()) < 560  # the size the probe used (466 / 551 bytes)
    with bounded():
        with pytest.raises(yamlio.YamlError, match="expands to more than 100000 values"):
            yamlio.load(bomb, "bomb.yaml")
    with bounded():
        with pytest.raises(MissionError, match="config:1:1: the document expands"):
            agent_config_from_yaml(bomb.encode())
    with bounded():
        with pytest.raises(ValueError, match="config: invalid YAML at line 1.*expands"):
            load_yaml_mapping(bomb.encode())
    path = tmp_path / "bomb.yaml"
    path.write_text(bomb)
    with bounded():
        assert cli.main(["validate", "--no-plugins", str(path)]) == 1
    err = capsys.readouterr().err
    assert "bomb.yaml:1:1: the document expands to more than 100000 values" in err
    assert len(err) < 1000


def test_aliases_within_the_bound_and_merge_keys_still_work():
    text = "base: &b {size: [0.1, 0.1, 0.1]}\nt: [{<<: *b, id: cup}, {<<: *b, id: mug, size: [1, 1, 1]}]\n"
    data, _ = yamlio.load(text)
    assert data["t"] == [
        {"size": [0.1, 0.1, 0.1], "id": "cup"},
        {"size": [1, 1, 1], "id": "mug"},  # an explicit key overrides a merged one
    ]
    # exactly at the bound: 1 + 2 * 50_000 nodes minus one
    small = laughs(levels=4, width=9)  # 9 ** 4 * ... well under the bound
    assert yamlio.load(small)[0]["targets"][0][0][0] == ["lol"] * 9


def test_expanded_size_is_exact():
    for levels, width in [(1, 9), (2, 3), (3, 4), (4, 2)]:
        _, node = yamlio.load(laughs(levels, width), max_nodes=10**9)
        # l0: 1 list + 9 strings = 10; each level: 1 + width * previous; the mapping holds
        # levels + 1 (key, value) pairs: keys 1 each, values sized as above, the last reused
        sizes = [10]
        for _ in range(1, levels):
            sizes.append(1 + width * sizes[-1])
        expected = 1 + sum(1 + s for s in sizes) + 1 + sizes[-1]
        assert yamlio.expanded_size(node, 10**9) == expected


def test_recursive_alias_is_refused():
    with pytest.raises(yamlio.YamlError, match="recursive alias"):
        yamlio.load("a: &a [1, *a]\n", "r.yaml")


def test_deep_nesting_gives_a_clean_error_not_a_recursion_error():
    for deep in (
        "a: " + "[" * 1000 + "]" * 1000,
        "a:\n" + "".join(f"{' ' * i}- \n" for i in range(1, 300)),
    ):
        with pytest.raises(yamlio.YamlError, match="nested deeper than 64 levels"):
            yamlio.load(deep, "deep.yaml")
    ok = "a: " + "[" * 60 + "]" * 60
    assert yamlio.load(ok)[0]["a"] is not None


def test_duplicate_keys_are_refused_with_both_lines(tmp_path, capsys):
    path = tmp_path / "dup.yaml"
    path.write_text("name: a\ntargets: [{id: cup}]\nbudget:\n  steps: 3\n  steps: 4\n")
    with pytest.raises(MissionError) as e:
        read_yaml(path.read_text(), "dup.yaml")
    assert "dup.yaml:5:3: duplicate key 'steps' (first at line 4)" in str(e.value)
    assert cli.main(["validate", "--no-plugins", str(path)]) == 1
    assert "dup.yaml:5:3: duplicate key 'steps'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="line 2.*duplicate key 'seed'"):
        load_yaml_mapping(b"seed: 1\nseed: 2\n")
    # equal after construction counts too (1 and 0x1 are the same int key)
    with pytest.raises(yamlio.YamlError, match="duplicate key 1"):
        yamlio.load("{1: a, 0x1: b}")


def test_size_bound(tmp_path):
    with pytest.raises(yamlio.YamlError, match="more than the 100 allowed"):
        yamlio.load("a: " + "x" * 200, max_bytes=100)
    path = tmp_path / "big.yaml"
    path.write_text("# " + "x" * (yamlio.MAX_BYTES + 10) + "\n")
    with pytest.raises(MissionError, match="big.yaml: .* bytes, more than the 1048576 allowed"):
        from genmos.mission.schema import load_mission

        load_mission(path)


def test_non_utf8_names_the_file_line_and_byte(tmp_path, capsys):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: m\ntargets: [{id: caf\xe9}]\n".encode("latin-1"))
    assert cli.main(["validate", "--no-plugins", str(path)]) == 1
    err = capsys.readouterr().err
    assert "latin1.yaml:2: not UTF-8 text: byte 26 (0xe9)" in err
    assert "Traceback" not in err
    with pytest.raises(MissionError, match="config:1: not UTF-8 text: byte 0"):
        agent_config_from_yaml(b"\xff\xfe")
    # a UTF-8 byte-order mark is fine
    assert yamlio.load("\ufeffa: 1".encode())[0] == {"a": 1}


def test_values_that_python_cannot_build_are_yaml_errors():
    with pytest.raises(yamlio.YamlError, match="YAML value error"):
        yamlio.load("a: " + "9" * 5000)
    with pytest.raises(yamlio.YamlError, match="YAML syntax error"):
        yamlio.load("a: !!python/object/apply:os.system ['true']")
    with pytest.raises(yamlio.YamlError, match="YAML syntax error"):
        yamlio.load("a: 1\n---\nb: 2\n")  # one document only
    assert yamlio.load("") == (None, None)
    assert yamlio.load("# only a comment\n") == (None, None)


def test_quoted_values_in_errors_are_bounded():
    huge = {"targets": [{"id": "cup", "size": ["x" * 100_000] * 3}], "seed": ["y" * 50_000] * 50}
    with pytest.raises(MissionError) as e:
        from genmos.mission.schema import AgentSpec

        parse(huge, AgentSpec)
    assert all(len(line) <= 400 for line in e.value.errors)
    assert len(str(e.value)) < 1500
    assert any(line.startswith("seed:") and "..." in line for line in e.value.errors)


@pytest.mark.parametrize(
    "load, error, kind",
    [
        ("genmos.mission.schema:load_mission", "genmos.spec:MissionError", "mission"),
        ("genmos.sim.worldfile:read_world", "genmos.sim.worldfile:WorldError", "world"),
        ("genmos.sweep.spec:load_sweep", "genmos.sweep.spec:SweepError", "sweep"),
    ],
)
def test_each_file_reader_names_the_file_and_its_kind_on_a_bad_file(tmp_path, load, error, kind):
    import importlib

    def named(text):
        module, name = text.split(":")
        return getattr(importlib.import_module(module), name)

    load, error = named(load), named(error)
    missing = tmp_path / "nothere.yaml"
    with pytest.raises(error) as raised:
        load(missing)
    assert raised.value.source == str(missing)
    assert raised.value.errors[0].startswith(f"cannot read the {kind} file: ")
    assert str(raised.value).startswith(f"{missing}: 1 error(s) in the {kind}:\n  cannot read")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: 1\na: 2\n")
    with pytest.raises(error) as raised:
        load(bad)
    assert raised.value.source == "bad.yaml"
    assert raised.value.errors == [
        "bad.yaml:2:1: duplicate key 'a' (first at line 1); a key may appear once in a mapping"
    ]


def test_load_file_without_an_error_class_lets_oserror_and_yamlerror_through(tmp_path):
    with pytest.raises(OSError):
        yamlio.load_file(tmp_path / "nothere.yaml")
    (tmp_path / "bad.yaml").write_text("[1, 2")
    with pytest.raises(yamlio.YamlError, match="bad.yaml:"):
        yamlio.load_file(tmp_path / "bad.yaml")
