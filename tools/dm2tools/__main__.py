"""python -m dm2tools: the dm2 command."""

from .cli import main

raise SystemExit(main())
