"""``python -m autograsp.cli``."""

from autograsp.cli import entry

entry()
