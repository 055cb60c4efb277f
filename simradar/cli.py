"""`simradar` command line.

  simradar generate --config CONFIG --out DIR [--scenes N] [--seconds S] [--seed K] [--resume | --overwrite]
                    [--workers N] [--ray ADDRESS] [--set key.path=value ...]
  simradar merge DIR
  simradar calibrate --target compare.json --params P1,P2 --out RIG.yaml --work DIR [--budget N] [--config CONFIG]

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
    gen.add_argument("--workers", type=int, default=1,
                     help="scenes simulated at once in a local process pool (default: %(default)s; see docs/SCALE.md)")
    gen.add_argument("--ray", dest="ray_address", metavar="ADDRESS",
                     help="shard the scenes over the Ray cluster at ADDRESS ('auto': the running one, 'local': "
                          "start one here with --workers CPUs; needs the 'ray' extra)")
    gen.add_argument("--no-progress", action="store_true", help="no progress bar")
    merge = sub.add_parser("merge", help="build the tables of DIR from its scene fragments (after per-node runs)")
    merge.add_argument("out", type=Path, metavar="DIR", help="dataroot holding every scene's files and fragment")
    _add_calibrate(sub, DEFAULT_CONFIG)
    return parser


def _add_calibrate(sub, default_config: Path) -> None:
    cal = sub.add_parser("calibrate", help="fit radar parameters to a target compare.json (star-vlm compare)")
    cal.add_argument("--target", type=Path, required=True, help="compare.json whose real side is the target")
    cal.add_argument("--config", type=Path, default=default_config, help="sim YAML to start from")
    cal.add_argument("--params", required=True,
                     help="comma-separated rig.radar parameters to fit, e.g. velocity_noise_mps,clutter_rate_per_sweep")
    cal.add_argument("--out", type=Path, required=True, help="rig YAML to write (camera + fitted radar)")
    cal.add_argument("--work", type=Path, required=True, help="folder for the candidate datasets and calibration.json")
    cal.add_argument("--budget", type=int, default=12, help="evaluations (datasets generated) in all")
    cal.add_argument("--grid-points", type=int, default=4, help="coarse grid levels per parameter")
    cal.add_argument("--bounds", action="append", default=[], metavar="NAME=LOW:HIGH",
                     help="search bounds of one parameter (default: simradar.calibrate.PARAMETERS), repeatable")
    cal.add_argument("--statistics", default=None, help="comma-separated statistics (default: radar-file ones)")
    cal.add_argument("--scenes", type=int, help="scenes per candidate (overrides the config)")
    cal.add_argument("--seconds", type=float, help="scene length in s per candidate (overrides the config)")
    cal.add_argument("--seed", type=int, help="seed of every candidate (overrides the config)")
    cal.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
                     help="override one sim config value, repeatable")


def _calibrate(args: argparse.Namespace) -> int:
    from simradar.calibrate import DEFAULT_STATISTICS, calibrate

    overrides = list(args.overrides)
    for key, value in (("scenes", args.scenes), ("scene_seconds", args.seconds), ("seed", args.seed)):
        if value is not None:
            overrides.append(f"{key}={value}")
    statistics = tuple(args.statistics.split(",")) if args.statistics else DEFAULT_STATISTICS
    bounds = {}
    for item in args.bounds:
        name, _, span = item.partition("=")
        try:
            low, high = (float(v) for v in span.split(":"))
        except ValueError:
            raise ConfigError(f"calibrate --bounds: '{item}' is not NAME=LOW:HIGH") from None
        bounds[name.strip()] = (low, high)
    best = calibrate(args.config, args.target, [p.strip() for p in args.params.split(",") if p.strip()], args.out,
                     args.work, budget=args.budget, grid_points=args.grid_points, overrides=overrides,
                     statistics=statistics, bounds=bounds)
    fitted = ", ".join(f"{k} = {v:.4g}" for k, v in best.values.items())
    print(f"simradar calibrate: {fitted} (summed gaps {best.objective:.4f}) -> {args.out}", file=sys.stderr)
    return 0


def _generate(args: argparse.Namespace) -> int:
    from simradar.config import load_sim_config
    from simradar.generate import generate

    overrides = list(args.overrides)
    for key, value in (("scenes", args.scenes), ("scene_seconds", args.seconds), ("seed", args.seed)):
        if value is not None:
            overrides.append(f"{key}={value}")
    config = load_sim_config(args.config, overrides)
    if args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    result = generate(config, args.out, resume=args.resume, overwrite=args.overwrite,
                      show_progress=not args.no_progress, workers=args.workers, ray_address=args.ray_address)
    print(f"simradar: wrote {result.scenes_total} scenes ({len(result.scenes_generated)} simulated now) to {result.root}",
          file=sys.stderr)
    return 0


def _merge(args: argparse.Namespace) -> int:
    from simradar.export.dataset import merge

    scenes = merge(args.out)
    print(f"simradar: merged {scenes} scenes in {args.out}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    from simradar.errors import SimulationInputError  # also the base of DatasetStateError and PlanError

    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        return {"calibrate": _calibrate, "merge": _merge, "generate": _generate}[args.command](args)
    except (ConfigError, SimulationInputError) as exc:  # bad input only: any other exception is a bug
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        print(f"simradar {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
