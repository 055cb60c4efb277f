"""`star-vlm` command line: one subcommand per module in `star_vlm.commands`.

Each command module defines `HELP` (one line), `add_arguments(parser)` and `main(args) -> int`.
Bad input ends with a one-line message on stderr and exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from star_vlm.errors import StarVLMError
from typedyaml import ConfigError

COMMANDS = ("run", "bench", "audit", "train", "eval", "score", "compare", "stress", "tad", "experiment")
TORCH_COMMANDS = ("run", "train", "eval", "experiment")


def _load(name: str):
    if name in TORCH_COMMANDS:
        # OpenMP threads sleep instead of spinning while they wait: on cores shared with other work, spinning
        # threads made a training step 5-10x slower (measured, benchmarks/bench_train.py notes). Set before torch
        # is imported, which the command modules do.
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return importlib.import_module(f"star_vlm.commands.{name}")


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="star-vlm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = next((a for a in argv if not a.startswith("-")), None)
    for name in COMMANDS:
        try:
            module = _load(name) if name == wanted else None
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("star_vlm.commands"):
                continue
            raise
        help_text = getattr(module, "HELP", None) if module else None
        command_parser = sub.add_parser(name, help=help_text or f"see star-vlm {name} --help")
        if module is not None:
            module.add_arguments(command_parser)
            command_parser.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv).parse_args(argv)
    try:
        return int(args._module.main(args) or 0)
    except (StarVLMError, ConfigError) as exc:
        print(f"star-vlm {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
