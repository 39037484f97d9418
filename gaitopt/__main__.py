"""``python -m gaitopt`` runs the command line."""

from .cli import main

raise SystemExit(main())
