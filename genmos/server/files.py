"""Which server files a gRPC client may name: only those inside ``genmos serve --data-dir``.

A CreateAgent config is written by the client, but its file paths (the ``from-file`` prior's
``path``, or any prior parameter named ``path``) are read on the server. Without a data folder
no client may name a server file; with one, a path is taken relative to it and must resolve
(symlinks and ``..`` followed) to a file inside it. The refusal reads the same whether or not
the file exists, and never shows where a path resolved to, so a client learns nothing about
the server's files outside the folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

PATH_KEYS = ("path",)


def confine(path: str, data_dir: Path | None, field: str) -> str:
    """The absolute path of ``path`` inside ``data_dir``; ValueError naming ``field`` otherwise."""
    if data_dir is None:
        raise ValueError(
            f"{field}: this server reads no files named by clients (start it with "
            "`genmos serve --data-dir DIR` to allow files inside DIR)"
        )
    root = data_dir.resolve()
    try:
        resolved = (root / path).resolve()
    except (OSError, RuntimeError, ValueError):  # a symlink loop, a NUL byte
        resolved = None
    if resolved is None or not resolved.is_relative_to(root) or resolved == root:
        raise ValueError(
            f"{field}: {path[:200]!r} is not a file inside the server's data folder: name it "
            "relative to that folder (no '..', no links out of it)"
        )
    return str(resolved)


def confine_prior_paths(spec: Any, data_dir: Path | None) -> Any:
    """``spec`` (a mission AgentSpec) with every prior path confined to ``data_dir``."""
    targets = []
    changed = False
    for i, target in enumerate(spec.targets):
        params = dict(target.prior.params)
        for key in PATH_KEYS:
            if key in params:
                where = f"targets[{i}].prior.params.{key}"
                if not isinstance(params[key], str):
                    raise ValueError(f"{where}: expected a file name (text)")
                params[key] = confine(params[key], data_dir, where)
                changed = True
        prior = target.prior.model_copy(update={"params": params})
        targets.append(target.model_copy(update={"prior": prior}))
    return spec.model_copy(update={"targets": targets}) if changed else spec
