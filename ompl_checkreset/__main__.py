"""``python -m ompl_checkreset``: the ``ompl-checkreset`` command."""

from ompl_checkreset.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
