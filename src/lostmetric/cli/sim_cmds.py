"""``lostmetric simulate``: make the simulated lab dataset, or a gallery of its frames."""

from __future__ import annotations

import argparse
from dataclasses import replace

from lostmetric.atomic import check_dir_target
from lostmetric.cli import options
from lostmetric.cli.output import wrote
from lostmetric.errors import InputError
from lostmetric.sources.run import is_dataset_entry


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` command to ``subparsers``."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate the lab robot (MuJoCo) and write a dataset",
        description="Simulate the paper's protocol in a MuJoCo scene: one training wander and "
        "several test wanders, with six camera signature types per frame. The same seed gives "
        "the same data.",
    )
    p.add_argument(
        "--scene",
        default="essex-lab",
        help="built-in scene (essex-lab, starmaze, four-rooms) or scene JSON file",
    )
    options.add_out(
        p, options.output_path, "dataset folder to write (with a bare --gallery: the PNG)"
    )
    options.add_seed(p, "dataset", "the simulated dataset", ("--seed",))
    p.add_argument(
        "--train-minutes",
        type=options.positive_up_to(options.MAX_MINUTES),
        default=60.0,
        help="training wander length in minutes (default 60)",
    )
    p.add_argument(
        "--test-minutes",
        type=options.positive_up_to(options.MAX_MINUTES),
        default=None,
        help="length of each test wander in minutes (default 18.75: ~5000 frames)",
    )
    p.add_argument(
        "--test-runs",
        type=options.count_up_to(options.MAX_RUNS),
        default=3,
        help="number of test wanders (default 3)",
    )
    p.add_argument("--save-frames", action="store_true", help="also store every frame as PNG")
    p.add_argument(
        "--projection",
        choices=("annulus", "equirect"),
        default="annulus",
        help="catadioptric annulus image (default) or equirectangular panorama",
    )
    p.add_argument(
        "--lighting",
        choices=("constant", "variable"),
        default="constant",
        help="constant lighting (default, as in the paper) or slowly varying",
    )
    options.add_hue_mean(p)
    p.add_argument(
        "--no-faults",
        action="store_true",
        help="no image noise, salt-and-pepper, dropped frames or bands",
    )
    p.add_argument(
        "--gallery",
        nargs="?",
        const=True,
        type=options.png_file,
        metavar="PNG",
        help="instead of a dataset, draw a few frames and their places on the plan into the "
        "PNG given by -o/--out (or, as before, named here)",
    )
    p.add_argument(
        "--jobs",
        type=options.count_up_to(options.MAX_JOBS),
        metavar="N",
        help="runs simulated at once, one process each (default: all cores; same output)",
    )
    options.add_no_progress(p)
    options.add_json(p, 'print {"wrote": [PATH]} as JSON')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Carry out ``lostmetric simulate``; returns the exit status."""
    from lostmetric.sources.sim import (
        DEFAULT_TEST_MINUTES,
        FaultConfig,
        SimConfig,
        gallery,
        load_scene,
        make_dataset,
    )

    cfg = SimConfig(projection=args.projection, lighting=args.lighting, hue_mean=args.hue_mean)
    if args.no_faults:
        cfg = replace(cfg, faults=FaultConfig.off())
    target = args.gallery
    if target is True and not args.out:
        raise InputError("give -o/--out PNG for the gallery")
    if args.out and target in (None, True):
        check = options.png_file if target else options.output_dir
        try:
            args.out = check(str(args.out))
        except argparse.ArgumentTypeError as exc:
            raise InputError(f"argument -o/--out: {exc}") from None
        target = args.out if target else None
    scene = load_scene(args.scene)
    if target:
        wrote(args, gallery(target, scene, seed=args.dataset_seed, config=cfg))
        return 0
    if not args.out:
        raise InputError("give -o/--out DIR for the dataset (or --gallery PNG)")
    check_dir_target(args.out, ("dataset.json",), is_dataset_entry)
    minutes = DEFAULT_TEST_MINUTES if args.test_minutes is None else args.test_minutes
    path = make_dataset(
        scene,
        args.out,
        seed=args.dataset_seed,
        train_minutes=args.train_minutes,
        test_minutes=minutes,
        test_runs=args.test_runs,
        save_frames=args.save_frames,
        progress=options.show_progress(args),
        config=cfg,
        n_jobs=args.jobs,
    )
    wrote(args, path)
    return 0
