"""``python -m anchorplan``: the same as the ``anchorplan`` command."""

from anchorplan.frontends.cli import main

if __name__ == "__main__":
    main()
