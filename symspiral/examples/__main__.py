"""``python -m symspiral.examples [NAME]``: print an example point set as CSV (no name: list them)."""

import sys

from ..errors import InputError
from . import csv_text, names


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    if not args:
        print("\n".join(names()))
        return 0
    try:
        sys.stdout.write(csv_text(args[0]))
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
