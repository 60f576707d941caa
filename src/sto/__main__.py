"""``python -m sto`` is the ``sto`` command."""

from sto.cli.app import main

raise SystemExit(main())
