"""``python -m quadgym train ...`` / ``python -m quadgym evaluate ...``."""

from __future__ import annotations

import sys
from collections.abc import Sequence

USAGE = "usage: python -m quadgym {train,evaluate} [args...]  (see <command> --help)"


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to ``quadgym.cli.train:main`` or ``quadgym.cli.evaluate:main``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(USAGE)
        return 0 if args else 2
    command, rest = args[0], args[1:]
    if command == "train":
        from quadgym.cli.train import main as run
    elif command == "evaluate":
        from quadgym.cli.evaluate import main as run
    else:
        print(f"unknown command {command!r}\n{USAGE}", file=sys.stderr)
        return 2
    return int(run(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
