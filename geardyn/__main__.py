"""``python -m geardyn`` runs the command line (the same as the ``geardyn`` command)."""

from .cli import main

main()
