"""`python -m trackbench` is the `trackbench` command."""

from trackbench.cli import main

raise SystemExit(main())
