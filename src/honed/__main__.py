"""``python -m honed`` runs the command line."""

from honed.cli import main

raise SystemExit(main())
