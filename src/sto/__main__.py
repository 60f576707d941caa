"""``python -m sto`` is the ``sto`` command."""

from .cli import main

raise SystemExit(main())
