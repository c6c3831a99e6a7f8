"""``python -m pantomime`` runs the command line."""

from .cli import run

run()
