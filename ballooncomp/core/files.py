"""Reading the files users share — scenarios, configs, run directories — safely.

Every file is read within limits that a real configuration never reaches and a runaway or
malicious one does at once (refused in well under a second): its size, how deeply its lists and
mappings nest, and how many values it holds with YAML aliases expanded (an "alias bomb" of a few
hundred bytes expands to billions). YAML is parsed by the safe loader (no objects are built, no
code runs), and a key given twice in a mapping is an error rather than a silent overwrite. Any
problem is one :class:`ConfigError` naming the file and what is wrong.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import re
import shutil
import stat
import tempfile
import tomllib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import yaml

from ballooncomp.core.errors import ConfigError, UserError, format_path

#: the largest file read, in bytes (a scenario with 10,000 stations is about 1 MB)
MAX_BYTES = 8_000_000
#: the largest JSON-lines log read (a training log's line is about 130 bytes: some two million
#: episodes; the paper preset's longest trial, from scratch, logs about 12 MB), read line by line
MAX_LOG_BYTES = 256_000_000
#: the deepest nesting of lists and mappings
MAX_DEPTH = 32
#: the most values a file may hold (numbers, strings, lists, mappings), aliases expanded
MAX_NODES = 200_000

KINDS = {".yaml": "yaml", ".yml": "yaml", ".toml": "toml", ".json": "json"}


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:  # the mark gives the line
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice; give it once", key_node.start_mark
                )
            seen[key] = True
        return super().construct_mapping(node, deep=deep)


# YAML 1.1's float needs a dot and a signed exponent, so PyYAML reads 1e9, 1E-3 or 1.5e3 as
# strings; YAML 1.2 (and JSON, TOML, Python) read them as numbers, as anyone writing them means.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [key for key, _ in pairs]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise ValueError(f"the key {twice[0]!r} is given twice; give it once")
    return dict(pairs)


#: what a configuration holds: what JSON can say (YAML's !!omap and !!pairs give tuples)
_PLAIN = (str, int, float, bool, type(None), dict, list, tuple)


def _not_plain(value: Any, label: str, path: tuple) -> ConfigError:
    """The error for a YAML or TOML value JSON cannot say: what it is, where, what to write."""
    if isinstance(value, datetime.date | datetime.time):
        what, fix = f"a date or time ({value.isoformat()})", "write it in quotes to give a string"
    elif isinstance(value, bytes):
        what, fix = "binary data (!!binary)", "write text"
    elif isinstance(value, set | frozenset):
        what, fix = "a set (!!set)", "write a list"
    else:
        what, fix = f"a {type(value).__name__}", "write a number, a string, a list or a mapping"
    where = f" at {format_path(path)}" if path else ""
    return ConfigError([f"{label} holds {what}{where}, which no field takes: {fix}"])


def check_size(data: Any, label: str) -> Any:
    """``data`` if it nests at most MAX_DEPTH deep, holds at most MAX_NODES values (shared
    values counted each time they appear, as anything reading it would meet them) and only
    values JSON can say (no dates, binary data or sets: the configuration is stored as JSON)."""
    count, stack = 0, [(data, 1, ())]
    while stack:
        value, depth, path = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ConfigError(
                [
                    f"{label} holds more than {MAX_NODES:,} values (aliases expanded); no configuration is that large"
                ]
            )
        if depth > MAX_DEPTH:
            raise ConfigError(
                [
                    f"{label} nests lists or mappings more than {MAX_DEPTH} deep; no configuration is that deep"
                ]
            )
        if isinstance(value, dict):
            for key, item in value.items():
                stack += [(key, depth + 1, path), (item, depth + 1, (*path, key))]
        elif isinstance(value, list | tuple):
            stack.extend((item, depth + 1, (*path, i)) for i, item in enumerate(value))
        elif not isinstance(value, _PLAIN):
            raise _not_plain(value, label, path)
    return data


def nesting(text: str, kind: str) -> int:
    """How deeply the text's lists and mappings nest, found without building them (parsers
    recurse per level: a deep enough file would exhaust the stack, or take seconds)."""
    if kind == "yaml":  # PyYAML's event parser is iterative; aliases are not expanded
        depth = deepest = 0
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.SequenceStartEvent | yaml.MappingStartEvent):
                depth += 1
                deepest = max(deepest, depth)
                if deepest > MAX_DEPTH:
                    break
            elif isinstance(event, yaml.SequenceEndEvent | yaml.MappingEndEvent):
                depth -= 1
        return deepest
    # JSON and TOML: brackets outside strings, counted with numpy (TOML's top level is a table)
    codes = np.frombuffer(_STRINGS.sub('""', text).encode(), dtype=np.uint8)
    opening = (codes == ord("[")) | (codes == ord("{"))
    closing = (codes == ord("]")) | (codes == ord("}"))
    return int(np.cumsum(opening.astype(np.int32) - closing).max(initial=0)) + (kind == "toml")


#: a quoted string in one line, either quote, escapes allowed
_STRINGS = re.compile(r""""(?:[^"\\\n]|\\.)*"|'[^'\n]*'""")


def parse_text(text: str, kind: str, label: str) -> Any:
    """Parse YAML, TOML or JSON text within the limits; problems are one ConfigError."""
    if len(text) > MAX_BYTES:
        raise ConfigError(
            [f"{label} is larger than {MAX_BYTES:,} bytes; no configuration is that large"]
        )
    try:
        deep = nesting(text, kind) > MAX_DEPTH
    except yaml.YAMLError:
        deep = False  # not valid YAML: the parse below says where
    if deep:
        raise ConfigError(
            [
                f"{label} nests lists or mappings more than {MAX_DEPTH} deep; no configuration is that deep"
            ]
        )
    try:
        if kind == "yaml":
            data = yaml.load(text, Loader=_UniqueKeyLoader)
        elif kind == "toml":
            data = tomllib.loads(text)
        elif kind == "json":
            data = json.loads(text, object_pairs_hook=_unique_pairs)
        else:
            raise ValueError(f"unknown kind {kind!r}")
    except RecursionError:
        raise ConfigError([f"{label} nests lists or mappings too deeply to read"]) from None
    except (yaml.YAMLError, tomllib.TOMLDecodeError, ValueError) as error:
        detail = " ".join(_without_content(error).split())
        raise ConfigError([f"{label} is not valid {kind.upper()}: {detail}"]) from None
    return check_size(data, label)


def _without_content(error: Exception) -> str:
    """A parser's message without the file's text: PyYAML's quotes the offending line (which
    may be anything, e.g. a line of a file a link leads to), so it is told by line and column."""
    mark = getattr(error, "problem_mark", None)
    if isinstance(error, yaml.MarkedYAMLError) and mark is not None:
        return f"{error.problem} (line {mark.line + 1}, column {mark.column + 1})"
    return str(error)


def require_regular_file(path: Path, what: str = "file", max_bytes: int = MAX_BYTES) -> None:
    """A ConfigError unless ``path`` is a regular file of at most ``max_bytes``: checked before
    anything opens it, as a pipe or a device (``/dev/zero``) would be read forever."""
    path = Path(path)
    try:
        status = path.stat()
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except OSError as error:
        raise ConfigError([f"cannot read {path}: {error.strerror}"]) from None
    if stat.S_ISDIR(status.st_mode):
        raise ConfigError([f"{path} is a directory, not a {what}"])
    if not stat.S_ISREG(status.st_mode):
        raise ConfigError([f"{path} is a device or a pipe, not a regular file; give a file"])
    if status.st_size > max_bytes:
        raise ConfigError(
            [f"{path} is {status.st_size:,} bytes, larger than the {max_bytes:,} a {what} may be"]
        )


def read_text(path: Path, what: str = "file") -> str:
    """A UTF-8 text file within the size limit; problems are one ConfigError naming it."""
    path = Path(path)
    require_regular_file(path, what)
    try:
        # A byte-order mark (as editors on Windows write) is no part of the text: YAML skips
        # it, JSON and TOML would refuse the file.
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{path} is a directory, not a {what}"]) from None
    except UnicodeDecodeError:
        raise ConfigError(
            [f"{path} is not a text file (not UTF-8); give a YAML, TOML or JSON {what}"]
        ) from None
    except OSError as error:
        raise ConfigError([f"cannot read {path}: {error.strerror}"]) from None


def read_config_file(path: Path, what: str = "configuration") -> Any:
    """Parse a YAML, TOML or JSON file by its suffix, safely and within the limits."""
    path = Path(path)
    kind = KINDS.get(path.suffix.lower())
    if kind is None:
        raise ConfigError(
            [f"{path}: unknown file type {path.suffix!r}; use .yaml, .yml, .toml or .json"]
        )
    return parse_text(read_text(path, what), kind, str(path))


def read_json_lines(path: Path) -> list[dict[str, Any]]:
    """Every line of a JSON-lines file (at most ``MAX_LOG_BYTES``) as a mapping, read line by
    line; a damaged line is named by its number."""
    path = Path(path)
    require_regular_file(path, "JSON-lines file", MAX_LOG_BYTES)
    rows = []
    try:
        with path.open(encoding="utf-8-sig") as lines:
            for number, line in enumerate(lines, start=1):
                if not line.strip():
                    continue
                if len(line) > MAX_BYTES:
                    raise ConfigError([f"{path}, line {number}, is longer than {MAX_BYTES:,}"])
                row = parse_text(line, "json", f"{path}, line {number},")
                if not isinstance(row, dict):
                    raise ConfigError([f"{path}, line {number}, is not a JSON object"])
                rows.append(row)
    except UnicodeDecodeError:
        raise ConfigError([f"{path} is not a text file (not UTF-8)"]) from None
    except OSError as error:
        raise ConfigError([f"cannot read {path}: {error.strerror}"]) from None
    return rows


# ------------------------------------------------------------------------------ writing
def _default_mode() -> int:
    """The mode a new file gets under this process's umask, as open() would give it."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_MODE = _default_mode()


@contextmanager
def writing(path: Path) -> Iterator[None]:
    """An OSError raised inside names ``path``: the file being written, not a temporary one
    (and write() on a full disk names no file at all)."""
    try:
        yield
    except OSError as error:
        raise OSError(error.errno, error.strerror, str(path)) from error


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never a part,
    with the permissions an ordinary new file gets (readable by others under the usual umask)."""
    _write_atomically(Path(path), lambda stream: stream.write(data))


def atomic_copy(source: Path, path: Path) -> None:
    """Copy the file ``source`` to ``path`` as :func:`atomic_write` writes, streamed (any size)."""
    with open(source, "rb") as reading:
        _write_atomically(Path(path), lambda stream: shutil.copyfileobj(reading, stream, 1 << 20))


def _write_atomically(path: Path, write: Callable[[BinaryIO], object]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with writing(path):
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        try:
            with os.fdopen(handle, "wb") as stream:
                write(stream)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(temporary, _MODE)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def inside(folder: str | Path, path: str | Path) -> bool:
    """Whether ``path``, links followed, lies in ``folder``: what a shared file may name."""
    try:
        return Path(path).resolve().is_relative_to(Path(folder).resolve())
    except (OSError, RuntimeError):  # a loop of links
        return False


def link_out_of(folder: str | Path, limit: int = 10_000) -> Path | None:
    """The first entry below ``folder`` (walked without following links) that resolves outside
    it — a link out, or a loop of links — or None when everything stays inside: what makes a
    shared folder unsafe to read as a whole. More than ``limit`` entries is a UserError."""
    folder = Path(folder)
    count = 0
    for parent, folders, files in os.walk(folder):  # links to folders are listed, not entered
        for name in [*folders, *files]:
            count += 1
            if count > limit:
                raise UserError(f"{folder} holds more than {limit:,} files and folders")
            if not inside(folder, Path(parent, name)):
                return Path(parent, name)
    return None


def confined(folder: str | Path, path: str | Path, what: str, name: str | None = None) -> Path:
    """``path`` resolved, if it lies in ``folder`` with links followed; else a ConfigError.

    What a shared file (a run directory, a checkpoint, a competition file or its output) names
    is read only inside the folder it came with, so that sharing one can never make a command
    read another file of the machine; ``what`` names that folder, e.g. "the run". The
    refused file is not opened: the message names it (as ``name``, how the shared file wrote
    it; default the path), never anything in it.
    """
    if not inside(folder, path):
        raise ConfigError(
            [
                f"{name or str(path)!r} lies outside {what} ({folder}); a shared file may name only "
                "files inside its own folder, not by an absolute path, ../ or a link out of it: "
                "copy the file into the folder and name it relative to the folder"
            ]
        )
    return Path(path).resolve()


def write_new_folder(folder: Path, files: dict[str, str]) -> None:
    """Write a folder that does not exist yet, holding ``files`` (relative path → text): all of
    them or, if anything fails, nothing (they are written into a hidden folder beside it first,
    which then takes its name)."""
    folder = Path(folder)
    if folder.exists() or folder.is_symlink():
        raise UserError(f"{folder} exists; give a new folder")
    writable_folder(folder.parent, "the folder")
    made = [
        path for path in (folder.parent, *folder.parent.absolute().parents) if not path.exists()
    ]
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}."))
    try:
        for name, text in files.items():
            path = staging / name
            path.parent.mkdir(parents=True, exist_ok=True)
            with writing(folder / name):
                path.write_text(text, encoding="utf-8")
        os.chmod(staging, 0o777 & ~(0o666 & ~_MODE))  # mkdtemp's 0o700: mkdir's mode instead
        os.rename(staging, folder)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        for path in made:  # the folders made for it, innermost first
            with contextlib.suppress(OSError):
                path.rmdir()
        raise


def output_path(path: str | Path, suffix: str) -> Path:
    """Where an output file will be written: ``suffix`` added when the name has none. Checked
    first — not a directory, in a folder that exists or can be made — so that a bad path fails
    before any work is done; nothing is created until the file is written."""
    path = Path(path)
    if not path.suffix and not path.is_dir():
        path = path.with_suffix(suffix)
    if path.is_dir():
        raise UserError(
            f"--out {path} is a directory; give a file name such as {path / ('flight' + suffix)}"
        )
    writable_folder(path.parent, "--out")
    return path


#: the free space a command that writes a folder of results asks for before it starts
MIN_FREE_BYTES = 10_000_000


def writable_folder(folder: Path, what: str, free: int = 0) -> None:
    """A UserError unless ``folder`` is, or can be made as, a writable directory on a disk with
    at least ``free`` bytes free (checked first, so that a command refused for space leaves
    nothing behind)."""
    existing = Path(folder).absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise UserError(f"{what} {folder}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UserError(f"{what} {folder}: {existing} is not writable")
    if free and (left := shutil.disk_usage(existing).free) < free:
        raise UserError(
            f"{what} {folder}: only {left:,} bytes are free on its disk, less than the "
            f"{free:,} this needs; free some space or choose a folder on another disk"
        )
