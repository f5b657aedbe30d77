"""``spheroid reproduce``: every figure and table of the paper's results from one command."""

from __future__ import annotations

import argparse

from ..core.errors import ConfigError

__all__ = ["add_parser"]


def _cmd(args: argparse.Namespace) -> int:
    from ..analysis.reproduce import figure_names, reproduce
    from ._output import prepare_output

    only = None
    if args.only:
        only = [s.strip() for s in args.only.split(",") if s.strip()]
        bad = [s for s in only if s not in figure_names()]
        if bad:
            raise ConfigError(f"--only: unknown figure(s) {', '.join(map(repr, bad))}; "
                              f"allowed: {', '.join(figure_names())}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.dpi < 10:
        raise ConfigError(f"--dpi must be >= 10, got {args.dpi}")
    with prepare_output(args.out, overwrite=args.overwrite, kind="reproduce",
                        fingerprint={"quick": bool(args.quick)}) as folder:
        index = reproduce(folder.path, only=only, quick=args.quick, workers=args.workers,
                          progress=not args.quiet, dpi=args.dpi)
    missing = {k: v["missing"] for k, v in index["figures"].items() if "missing" in v}
    made = [k for k, v in index["figures"].items() if "missing" not in v and "error" not in v]
    print(f"wrote {len(index['files'])} files for {', '.join(made) or 'nothing'} to "
          f"{args.out} in {index['wall_s']} s (index.json lists them)")
    for k, why in missing.items():
        print(f"  not produced: {k}: {why}")
    for note in index["notes"]:
        print(f"  note: {note}")
    failed = {k: v["error"] for k, v in index["figures"].items() if "error" in v}
    for k, why in failed.items():
        print(f"  FAILED: {k}: {why}")
    return 1 if failed else 0


def add_parser(subparsers) -> None:
    """Register ``spheroid reproduce``."""
    p = subparsers.add_parser(
        "reproduce", help="regenerate the paper's figures (2-9, S1-S7) and Table 3",
        description="Regenerate every result figure and table of the paper: PNG + PDF per "
        "figure, the data behind it (netCDF), OUT/index.json. Computed datasets are cached "
        "in OUT/data/ by a hash of their configuration and reused on re-runs into the same "
        "folder; a folder holding other results is refused.")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--overwrite", action="store_true",
                   help="delete the earlier results (and cache) in --out and start over")
    p.add_argument("--only", default=None,
                   help="comma-separated figures, e.g. fig5,fig6 (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="reduced run (N = 24, fewer sweep values) for smoke testing")
    p.add_argument("--workers", type=int, default=None,
                   help="processes for the simulations (default: all cores)")
    p.add_argument("--dpi", type=int, default=130, help="PNG resolution (default 130)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd)
