"""TrackBench: operates a tracked-vehicle brake test bench (see README.md)."""

__version__ = "0.1.0"
