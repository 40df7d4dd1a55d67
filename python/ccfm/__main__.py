"""python3 -m ccfm reproduce [--out DIR]: the paper's figures, reproduced and corrected."""
import argparse
import sys

from .reproduce import reproduce


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m ccfm", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reproduce", help="make every figure and results/index.html")
    r.add_argument("--out", default="results", help="output directory (default: results)")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    args = p.parse_args(argv)
    try:
        reproduce(args.out, progress=not args.quiet)
    except Exception as e:  # a clear message, not a traceback, for the user
        from . import InputError
        if isinstance(e, InputError):
            print(f"ccfm: error: {e}", file=sys.stderr)
            return 2
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main())
