"""Output paths checked before a command does any work: a run never ends in a traceback because
its ``--plot``, ``--save`` or ``--out`` path cannot be written.

Each command declares its outputs with ``set_defaults(outputs={option_dest: IMAGE | FILE | DIR})``;
:func:`check_outputs` checks those given.
"""

from __future__ import annotations

import os
from pathlib import Path

from railprof_core.errors import ParameterError

IMAGE = "image"
"""A figure file: its folder exists and its suffix is a format matplotlib writes."""
FILE = "file"
"""A data file: its folder exists and it is not a directory."""
DIR = "dir"
"""A folder (created if missing): not a file, and it or its nearest existing parent is writable."""


def _option(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def _writable_dir(d: Path, option: str, path: Path) -> None:
    if not d.is_dir():
        raise ParameterError(f"{option} {path}: the folder {d} does not exist; create it or choose another path")
    if not os.access(d, os.W_OK | os.X_OK):
        raise ParameterError(f"{option} {path}: the folder {d} is not writable; choose another path")


def check_output(path: str, kind: str, option: str) -> None:
    """Raise :class:`ParameterError` (naming the option and the path) if ``path`` cannot be
    written as a ``kind`` output."""
    p = Path(path)
    if kind == DIR:
        if p.exists() and not p.is_dir():
            raise ParameterError(f"{option} {p} is a file; give a folder for the outputs")
        d = p
        while not d.exists():  # ends at "." or "/"
            d = d.parent
        _writable_dir(d, option, p)
        return
    if p.is_dir():
        raise ParameterError(f"{option} {p} is a folder; give a file name")
    _writable_dir(p.parent, option, p)
    if kind == IMAGE:
        from matplotlib.figure import Figure

        formats = Figure().canvas.get_supported_filetypes()
        if p.suffix.lstrip(".").lower() not in formats:
            raise ParameterError(f"{option} {p}: unknown image format {p.suffix or '(no suffix)'!r}; "
                                 f"end the name in .png (or .{', .'.join(sorted(formats))})")


def check_outputs(args) -> None:
    """:func:`check_output` for every output the command declared and the user gave."""
    for dest, kind in getattr(args, "outputs", {}).items():
        value = getattr(args, dest, None)
        if value:
            check_output(value, kind, _option(dest))
