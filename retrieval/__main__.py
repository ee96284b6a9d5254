"""``python -m retrieval``: the command line ``nodalgraph-retrieval`` (see `retrieval.cli`)."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
