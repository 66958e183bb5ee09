"""`ballooncomp serve`: a local, read-only web page of the runs and competitions under a folder.

The index lists every run directory (``run.json``) and competition output (``marks.json``)
under the folder, with its summary and a training curve, each opening its replay page, made
when first asked for and kept while its files do not change. Only GET and HEAD are answered;
nothing is ever written under the folder; a path is read only when it resolves (links
followed) inside the folder; a damaged directory shows its one-line problem in the index,
never a traceback. Bound to 127.0.0.1 unless another host is named.
"""

from __future__ import annotations

import html
import io
import threading
from collections.abc import Iterator
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, quote, urlparse

from ballooncomp.core.errors import UserError
from ballooncomp.core.files import inside
from ballooncomp.train import rundir
from ballooncomp.train.summary import RunSummary
from ballooncomp.viewer import sources
from ballooncomp.viewer.page import render_page

#: how deep under the folder runs and competitions are looked for
MAX_DEPTH = 4
#: the most directories listed
MAX_LISTED = 500


def found(root: Path) -> Iterator[tuple[str, Path]]:
    """("run" | "competition", folder) under ``root`` (itself included), breadth first, at most
    MAX_DEPTH levels down and MAX_LISTED in all; a listed folder is not looked into."""
    level, listed = [root], 0
    for _ in range(MAX_DEPTH + 1):
        following = []
        for folder in level:
            if not inside(root, folder):
                continue
            kind = (
                "run" if sources.is_run(folder)
                else "competition" if sources.is_competition(folder)
                else None
            )  # fmt: skip
            if kind is not None:
                yield kind, folder
                listed += 1
                if listed >= MAX_LISTED:
                    return
                continue
            try:
                following += sorted(child for child in folder.iterdir() if child.is_dir())
            except OSError:
                continue
        level = following


def run_row(folder: Path) -> str:
    """A run's summary, or the problem that keeps it from having one."""
    summary_path = folder / "summary.json"
    if not summary_path.exists():
        return "training, or stopped before its summary"
    try:
        summary = RunSummary.read(summary_path)
    except UserError as error:
        return html.escape(str(error))
    return html.escape(
        f"{summary.curriculum} curriculum, {summary.preset} preset, seed {summary.seed}: "
        f"{summary.training_steps:,} steps, {summary.tasks} tasks; final success "
        f"{summary.final_success:.3f} stochastic, {summary.final_greedy_success:.3f} greedy; "
        f"{'solved' if summary.solved else 'not solved'}, {summary.wall_seconds:.1f} s"
    )


def training_curve(folder: Path) -> bytes:
    """A PNG of the run's test success against training steps (from test.jsonl)."""
    from matplotlib.figure import Figure

    def number(value: Any) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    rows = [
        row
        for row in rundir.read_jsonl(folder / "test.jsonl")
        if row.get("kind") == "task"
        and number(row.get("total_steps"))
        and number(row.get("success"))
    ]  # a damaged row is left out of the curve
    figure = Figure(figsize=(4.2, 2.2), dpi=90, layout="constrained")
    axes = figure.add_subplot()
    axes.plot([row["total_steps"] for row in rows], [row["success"] for row in rows], lw=1.2)
    axes.set(xlabel="training steps", ylabel="test success", ylim=(-0.02, 1.02))
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def _stamp(folder: Path) -> tuple:
    """What a cached page depends on: the folder's files' sizes and times."""
    try:
        return tuple(
            sorted(
                (p.name, p.stat().st_size, p.stat().st_mtime_ns)
                for p in folder.iterdir()
                if p.is_file()
            )
        )
    except OSError:
        return ()


class Site:
    """The pages of one folder, made on request and cached."""

    def __init__(self, root: Path, attempts: int = 20) -> None:
        self.root = root.resolve()
        self.attempts = attempts
        self._cache: dict[tuple, bytes] = {}
        self._lock = threading.Lock()

    def resolve(self, relative: str) -> Path:
        """The folder ``relative`` names, when it and every file in it lie inside the root
        (a link to a file elsewhere would let the page read it)."""
        path = (self.root / relative).resolve()
        if not inside(self.root, path) or not path.is_dir():
            raise PermissionError(relative)
        if any(not inside(self.root, child) for child in path.iterdir()):
            raise PermissionError(relative)
        return path

    def cached(self, key: tuple, make: Any) -> bytes:
        with self._lock:
            if key in self._cache:
                return self._cache[key]
        value = make()
        with self._lock:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = value
        return value

    def index(self) -> bytes:
        rows = []
        for kind, folder in found(self.root):
            relative = folder.relative_to(self.root).as_posix() or "."
            link = quote(relative)
            if kind == "run":
                detail = run_row(folder)
                curve = f'<img alt="training curve" src="/curve?path={link}">'
            else:
                detail = "a competition: every balloon of every flight, and the scoreboard"
                curve = ""
            rows.append(
                f"<tr><td>{kind}</td><td><a href='/replay?path={link}'>{html.escape(relative)}</a>"
                f"</td><td>{detail}</td><td>{curve}</td></tr>"
            )
        body = "".join(rows) or "<tr><td colspan=4>no run or competition directories here</td></tr>"
        page = (
            "<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>ballooncomp: "
            f"{html.escape(self.root.name)}</title><style>body{{font-family:system-ui;margin:18px}}"
            "td,th{border-bottom:1px solid #ddd;padding:4px 10px;text-align:left;vertical-align:top}"
            "table{border-collapse:collapse}</style></head><body>"
            f"<h1>{html.escape(str(self.root))}</h1><p>Runs and competitions under this folder "
            "(read-only). Each opens its replay.</p><table><tr><th>kind</th><th>folder</th>"
            f"<th>summary</th><th>training</th></tr>{body}</table></body></html>"
        )
        return page.encode("utf-8")

    def replay(self, relative: str) -> bytes:
        folder = self.resolve(relative)

        def make() -> bytes:
            if sources.is_competition(folder):
                data = sources.from_competition(folder)
            elif sources.is_run(folder):
                data = sources.from_run(folder, None, self.attempts, 0)
            else:
                raise PermissionError(relative)
            return render_page(data).encode("utf-8")

        return self.cached(("replay", str(folder), _stamp(folder)), make)

    def curve(self, relative: str) -> bytes:
        folder = self.resolve(relative)
        if not sources.is_run(folder):
            raise PermissionError(relative)
        return self.cached(("curve", str(folder), _stamp(folder)), lambda: training_curve(folder))


def handler(site: Site) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        server_version = "ballooncomp"

        def log_message(self, format: str, *args: Any) -> None:  # quiet: the CLI says what runs
            pass

        def _send(self, status: HTTPStatus, body: bytes, kind: str) -> None:
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command != "HEAD":
                self.wfile.write(body)

        def do_GET(self) -> None:
            url = urlparse(self.path)
            relative = parse_qs(url.query).get("path", ["."])[0]
            try:
                if url.path == "/":
                    self._send(HTTPStatus.OK, site.index(), "text/html; charset=utf-8")
                elif url.path == "/replay":
                    self._send(HTTPStatus.OK, site.replay(relative), "text/html; charset=utf-8")
                elif url.path == "/curve":
                    self._send(HTTPStatus.OK, site.curve(relative), "image/png")
                else:
                    self._send(HTTPStatus.NOT_FOUND, b"not found", "text/plain")
            except PermissionError:
                self._send(
                    HTTPStatus.FORBIDDEN,
                    b"not a run or competition under this folder",
                    "text/plain",
                )
            except UserError as error:
                message = html.escape(str(error)).encode("utf-8")
                self._send(HTTPStatus.UNPROCESSABLE_ENTITY, message, "text/plain; charset=utf-8")
            except Exception as error:  # a damaged folder must not take the server down
                message = f"cannot show this folder: {type(error).__name__}: {error}"
                self._send(
                    HTTPStatus.INTERNAL_SERVER_ERROR,
                    html.escape(message).encode("utf-8"),
                    "text/plain; charset=utf-8",
                )

        do_HEAD = do_GET

        def _refuse(self) -> None:
            self._send(HTTPStatus.METHOD_NOT_ALLOWED, b"read-only", "text/plain")

        do_POST = do_PUT = do_DELETE = do_PATCH = _refuse

    return Handler


def make_server(root: Path, host: str = "127.0.0.1", port: int = 8765) -> ThreadingHTTPServer:
    """The server of ``root`` (not yet serving: call ``serve_forever``)."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(f"{root} is not a folder; give the folder that holds runs or competitions")
    try:
        return ThreadingHTTPServer((host, port), handler(Site(root)))
    except OSError as error:
        raise UserError(
            f"cannot listen on {host}:{port}: {error.strerror}; try another --port"
        ) from None
