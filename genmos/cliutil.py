"""What every ``genmos`` sub-command shares: the help formatter and the one way to add a command.

A command's help is written once, as a block a user reads (see :func:`add_command`): its one-line
summary, its description and its examples, so each command module holds only its flags and its
code.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

EXAMPLE_HEADS = ("example:", "examples:")


class HelpFormatter(argparse.HelpFormatter):
    """Fills description paragraphs to the terminal; keeps an ``example(s):`` block as written."""

    def _fill_text(self, text, width, indent):
        if text.lstrip().startswith(EXAMPLE_HEADS):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        paragraphs = [p for p in text.split("\n\n") if p.strip()]
        fill = super()._fill_text
        return "\n\n".join(fill(p, width, indent) for p in paragraphs)


def split_help(text: str) -> tuple[str, str, str]:
    """(summary, description, epilog) of a help block.

    The block is the summary line, a blank line, the description (paragraphs, refilled to the
    terminal), a blank line, and the ``example:`` / ``examples:`` block, kept as written.
    """
    summary, _, rest = text.strip("\n").partition("\n\n")
    start = min((i for h in EXAMPLE_HEADS if (i := rest.find("\n\n" + h)) >= 0), default=-1)
    if "\n" in summary or start < 0:
        raise ValueError("a command's help: a summary line, its description, then examples")
    return summary, rest[:start], rest[start + 2 :]


def add_command(
    subparsers, name: str, func: Callable[[argparse.Namespace], int | None], text: str
) -> argparse.ArgumentParser:
    """Add the sub-command ``name``, which runs ``func(args)``, with its help ``text``.

    ``text`` is the help block :func:`split_help` reads; returns the parser for the flags.
    """
    summary, description, epilog = split_help(text)
    parser = subparsers.add_parser(
        name,
        help=summary,
        description=description,
        epilog=epilog,
        formatter_class=HelpFormatter,
    )
    parser.set_defaults(func=func)
    return parser
