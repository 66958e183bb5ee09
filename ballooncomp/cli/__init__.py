"""The `ballooncomp` command line (typer)."""

from ballooncomp.cli.app import app

__all__ = ["app"]
