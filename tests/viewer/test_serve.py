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


def test_damaged_and_hostile_runs_are_shown_as_text(tmp_path):
    root = tmp_path / "root"
    run = root / "hostile"
    run.mkdir(parents=True)
    (run / "run.json").write_text('{"format": "ballooncomp run", "version": 1}')
    summary = {
        "format_version": 1, "trial": 0, "seed": 0, "preset": "<img src=x onerror=alert(1)>",
        "curriculum": "<b>bold</b>", "parameter": "p", "training_steps": 1, "tasks": 1,
        "episodes": 1, "final_test_reward": 0.0, "final_success": 0.0,
        "final_retest_reward": 0.0, "final_greedy_success": 0.0, "final_greedy_reward": 0.0,
        "solved": False, "wall_seconds": 1.0, "finished_at": 0.0, "task_list": [],
    }  # fmt: skip
    import json as _json

    (run / "summary.json").write_text(_json.dumps(summary))
    (run / "test.jsonl").write_text('{"kind": "task", "total_steps": {"x": 1}, "success": [1]}\n')
    server = make_server(root, port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}"
        text = get(url + "/")[1].decode()
        assert "<img src=x" not in text and "&lt;img src=x" in text and "<b>" not in text
        status, body = get(url + "/curve?path=hostile")  # the damaged row is left out
        assert status == 200 and body[:8] == b"\x89PNG\r\n\x1a\n"
        status, body = get(url + "/replay?path=hostile")  # no checkpoints: one message
        assert status in (422, 500) and body
    finally:
        server.shutdown()
        server.server_close()


def test_a_file_linked_from_outside_is_not_read(tmp_path, served):
    root, url, _ = served
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "marks.json").write_text("{}")
    inner = root / "linked"
    inner.mkdir()
    (inner / "marks.json").symlink_to(outside / "marks.json")
    try:
        assert get(f"{url}/replay?path=linked")[0] == 403
    finally:
        (inner / "marks.json").unlink()
        inner.rmdir()
