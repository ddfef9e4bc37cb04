"""``python -m colmap_holdout``."""

from colmap_holdout.commands import main

if __name__ == "__main__":
    main()
