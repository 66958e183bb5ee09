"""Reading configuration files users share: YAML, TOML or JSON, one clear error otherwise."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import yaml

from ballooncomp.core.errors import ConfigError, UserError


def read_config_file(path: Path) -> Any:
    """Parse a YAML, TOML or JSON file; syntax errors become a one-line ConfigError."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except UnicodeDecodeError:
        raise ConfigError(
            [f"{path} is not a text file (not UTF-8); give a YAML, TOML or JSON scenario"]
        ) from None
    except OSError as error:
        raise ConfigError([f"cannot read {path}: {error.strerror}"]) from None
    suffix = path.suffix.lower()
    try:
        if suffix in (".yaml", ".yml"):
            return yaml.safe_load(text)
        if suffix == ".toml":
            return tomllib.loads(text)
        if suffix == ".json":
            return json.loads(text)
    except (yaml.YAMLError, tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        detail = " ".join(str(error).split())
        raise ConfigError([f"{path} is not valid {suffix[1:].upper()}: {detail}"]) from None
    raise ConfigError([f"{path}: unknown file type {suffix!r}; use .yaml, .yml, .toml or .json"])


def output_path(path: str | Path, suffix: str) -> Path:
    """Where an output file will be written: ``suffix`` added when the name has none; checked
    (and its folder made) first, so that a bad path fails before any work is done."""
    path = Path(path)
    if not path.suffix and not path.is_dir():
        path = path.with_suffix(suffix)
    if path.is_dir():
        raise UserError(
            f"--out {path} is a directory; give a file name such as {path / ('flight' + suffix)}"
        )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserError(f"cannot write {path}: {error.strerror} ({error.filename})") from None
    return path
