"""``python -m geardyn.cli`` runs the command line."""

from . import main

main()
