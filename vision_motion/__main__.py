"""``python -m vision_motion`` runs the command-line interface."""
from .cli import main

raise SystemExit(main())
