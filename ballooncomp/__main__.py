"""``python -m ballooncomp``: the command line."""

from ballooncomp.cli import app

app(prog_name="ballooncomp")
