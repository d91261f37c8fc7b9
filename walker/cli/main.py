"""Entry point of the ``walker`` console script.

Sub-command modules are listed in ``SUBCOMMANDS``; each defines ``register(subparsers)`` which adds its parser and
sets ``func`` (called with the parsed namespace, returns the exit code). Modules import heavy libraries (MuJoCo,
Pinocchio) inside ``func`` so that ``walker --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from walker.errors import WalkerError

SUBCOMMANDS: tuple[str, ...] = (
    "walker.cli.lipm",
    "walker.cli.model",
    "walker.cli.sweep",
    "walker.cli.report",
    "walker.cli.compare",
    "walker.cli.walk",
    "walker.cli.push",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="walker", description="Humanoid balance-control testbed.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except WalkerError as exc:
        print(f"walker {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"walker {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
