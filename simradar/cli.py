"""`simradar` command line.

  simradar generate --config CONFIG --out DIR [--scenes N] [--seconds S] [--seed K] [--resume | --overwrite]
                    [--set key.path=value ...]

Bad input (unknown or impossible config values, a missing config file, an occupied DIR without --resume or
--overwrite) ends with a one-line message on stderr and exit code 2, before anything is written.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from typedyaml import ConfigError


class _Parser(argparse.ArgumentParser):
    """argparse that exits with 2 and one line (its default usage block is replaced by the message only)."""

    def error(self, message: str) -> None:  # noqa: D401
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    from simradar.config import DEFAULT_CONFIG

    parser = _Parser(prog="simradar", description="Radar-camera driving simulator with exact truth.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    gen = sub.add_parser("generate", help="simulate scenes and write them as a nuScenes dataset with truth/")
    gen.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="sim YAML (default: %(default)s)")
    gen.add_argument("--out", type=Path, required=True, help="dataroot to write")
    gen.add_argument("--scenes", type=int, help="number of scenes (overrides the config's 'scenes')")
    gen.add_argument("--seconds", type=float, help="scene length in s (overrides 'scene_seconds')")
    gen.add_argument("--seed", type=int, help="run seed (overrides 'seed')")
    mode = gen.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="keep finished scenes of DIR, redo the rest")
    mode.add_argument("--overwrite", action="store_true", help="delete a previous simradar dataset in DIR first")
    gen.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                     help="override one config value (YAML syntax), repeatable")
    gen.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _generate(args: argparse.Namespace) -> int:
    from simradar.config import load_sim_config
    from simradar.generate import generate

    overrides = list(args.overrides)
    for key, value in (("scenes", args.scenes), ("scene_seconds", args.seconds), ("seed", args.seed)):
        if value is not None:
            overrides.append(f"{key}={value}")
    config = load_sim_config(args.config, overrides)
    result = generate(config, args.out, resume=args.resume, overwrite=args.overwrite,
                      show_progress=not args.no_progress)
    print(f"simradar: wrote {result.scenes_total} scenes ({len(result.scenes_generated)} simulated now) to {result.root}",
          file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    from simradar.errors import SimulationInputError  # also the base of DatasetStateError and PlanError

    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        return _generate(args)
    except (ConfigError, SimulationInputError) as exc:  # bad input only: any other exception is a bug
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        print(f"simradar {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
