"""Command-line plumbing shared by every command line of the project (``campaigns`` CLIs and
``scripts/``): one-line errors, exit code 2."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

__all__ = ["OneLineParser", "RaisingParser", "UsageError", "output_folder", "positive_float",
           "scale_factor", "fail", "read_json"]


class OneLineParser(argparse.ArgumentParser):
    """``argparse`` that reports a bad option as one line on stderr (``PROG: error: ...``)
    and exits 2."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse's hook
        fail(f"{self.prog}: error: {message}")


class UsageError(Exception):
    """Bad command line or input: the CLI reports it as one line and exits 2."""


class RaisingParser(argparse.ArgumentParser):
    """``argparse`` that raises :class:`UsageError` (one line, no usage block) instead of
    exiting, for CLIs that validate more before they report."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse's hook
        raise UsageError(message)


def fail(message: str, code: int = 2) -> None:
    """Print ``message`` as one line on stderr and exit with ``code``."""
    print(" ".join(str(message).split()), file=sys.stderr)
    raise SystemExit(code)


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def scale_factor(text: str) -> float:
    """A parameter scale: a number in (0, 3]."""
    value = positive_float(text)
    if value > 3.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 3], got {text}")
    return value


def output_folder(given: str | None, stem: str) -> Path:
    """A command's ``--out``: the folder given, or ``results/STEM-<UTC time>`` (e.g.
    ``results/landslide-smpc-20261216T120000Z``).

    Raises
    ------
    UsageError
        The path exists and is not a folder.
    """
    out = Path(given) if given else Path("results") / (
        f"{stem}-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}")
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a folder")
    return out


def read_json(path: str | Path):
    """The JSON document at ``path``, or :class:`UsageError` with one line naming the file and
    why (cannot read, not JSON)."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise UsageError(f"{path}: cannot read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}: not JSON ({exc})") from None
