"""Writing a replay page: the template, the script and Plotly, all inlined in one HTML file."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

from ballooncomp.core.errors import UserError
from ballooncomp.core.files import atomic_write, output_path


def plotly_js() -> str:
    """Plotly's browser bundle from the plotly package (the ``[viewer]`` extra): inlined, the
    page needs no network when it is opened."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError:
        raise UserError(
            "the replay page draws with Plotly: install the extra with "
            "pip install 'ballooncomp[viewer]'"
        ) from None
    return get_plotlyjs()


def render_page(data: dict[str, Any]) -> str:
    """The page's HTML for a replay's data (:func:`ballooncomp.viewer.model.replay`)."""
    folder = resources.files("ballooncomp.viewer")
    template = folder.joinpath("replay.html").read_text(encoding="utf-8")
    script = folder.joinpath("replay.js").read_text(encoding="utf-8")
    # "<", ">" and "&" could end the script element the data sits in or change how the parser
    # reads it ("</script>", "<!--"): JSON spells them as \\u escapes, which mean the same
    payload = (
        json.dumps(data, allow_nan=False, separators=(",", ":"))
        .replace("<", "\\u003c")
        .replace(">", "\\u003e")
        .replace("&", "\\u0026")
    )
    title = data["title"].replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return template.format(
        title=title, plotly=plotly_js(), data=payload, script=script, version=_version()
    )


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ballooncomp")
    except PackageNotFoundError:  # pragma: no cover - a source tree without metadata
        return "(development)"


def write_replay(data: dict[str, Any], path: str | Path) -> Path:
    """Write the replay page; the folder must exist or be creatable."""
    path = output_path(path, ".html")
    atomic_write(path, render_page(data).encode("utf-8"))
    return path
