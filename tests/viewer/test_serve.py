"""`ballooncomp serve`: read-only, inside its folder, every damaged directory one message."""

from __future__ import annotations

import threading
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from ballooncomp.competition import fly_competition, load_competition
from ballooncomp.competition.report import write_outputs
from ballooncomp.core.errors import UserError
from ballooncomp.viewer.serve import make_server


def snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    root = tmp_path_factory.mktemp("served")
    cup = {
        "name": "Served Cup",
        "field": [{"name": "Planner", "pilot": "planner"}, {"name": "Hover", "pilot": "hover"}],
        "flights": [{"name": "JDG", "scenario": "task:jdg"}],
    }
    competition, _ = load_competition(cup)
    write_outputs(fly_competition(competition), root / "cups" / "served")
    damaged = root / "runs" / "damaged"
    damaged.mkdir(parents=True)
    (damaged / "run.json").write_text('{"format": "ballooncomp run", "version": 1}')
    (damaged / "summary.json").write_text("{ not json")
    outside = tmp_path_factory.mktemp("outside")
    (outside / "secret.txt").write_text("secret")
    (root / "link").symlink_to(outside, target_is_directory=True)
    server = make_server(root, port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    before = snapshot(root)
    yield root, f"http://127.0.0.1:{server.server_address[1]}", before
    server.shutdown()
    server.server_close()


def get(url: str, method: str = "GET") -> tuple[int, bytes]:
    request = urllib.request.Request(url, method=method)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def test_the_index_lists_runs_and_competitions_with_their_summaries(served):
    _, url, _ = served
    status, body = get(url + "/")
    text = body.decode()
    assert status == 200
    assert "cups/served" in text and "runs/damaged" in text
    assert "not valid JSON" in text  # the damaged run's summary: its problem, not a traceback


def test_a_competitions_replay_is_served(served):
    _, url, _ = served
    status, body = get(url + "/replay?path=cups/served")
    assert status == 200 and b'id="replay-data"' in body and b"Served Cup" in body


def test_nothing_outside_the_folder_and_nothing_written(served):
    root, url, before = served
    for path in ("..", "../..", "/etc", "link", "cups/served/../../..", "runs"):
        status, _ = get(f"{url}/replay?path={path}")
        assert status == 403, path
    assert get(url + "/curve?path=cups/served")[0] == 403  # a competition has no curve
    assert get(url + "/nothing")[0] == 404
    for method in ("POST", "PUT", "DELETE"):
        assert get(url + "/", method)[0] == 405
    assert snapshot(root) == before


def test_a_folder_that_is_not_one_is_refused(tmp_path):
    with pytest.raises(UserError, match="is not a folder"):
        make_server(tmp_path / "missing", port=0)
