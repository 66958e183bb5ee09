"""Errors that users see: one line per problem, naming the field, the bad value and the fix."""

from __future__ import annotations

import difflib
import errno
import types
import typing
from collections.abc import Iterable, Sequence
from typing import Any

from pydantic import BaseModel, ValidationError


class UserError(ValueError):
    """Bad input from the user (a file, a setting, a request): reported in one clear message."""


def os_error_message(error: OSError) -> str:
    """An OSError as one line for the user: what failed, on which file, and for a full disk
    what to do."""
    text = f"{error.strerror or error}: {error.filename}" if error.filename else str(error)
    if error.errno in (errno.ENOSPC, errno.EDQUOT):
        text += "; free some space (or choose a folder on another disk) and run the command again"
    return text


class ConfigError(UserError):
    """A scenario or training configuration is invalid. ``problems`` holds one line each."""

    def __init__(self, problems: str | Sequence[str], source: str | None = None) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        self.source = source
        where = f" in {source}" if source else ""
        lines = "\n".join(f"  {problem}" for problem in self.problems)
        super().__init__(f"invalid configuration{where}:\n{lines}")


class UnknownOptionError(ConfigError, TypeError):
    """A keyword that is no field of the configuration: also a TypeError ("unexpected keyword
    argument"), as Python raises for a function, which tools that probe optional keywords
    (torchrl's ``GymEnv`` passes ``frameskip``) expect."""

    def __init__(self, problems: str | Sequence[str], source: str | None = None) -> None:
        super().__init__(problems, source)
        # Gymnasium re-raises it with its own context, as type(error)(message): keep it one line.
        self.args = ("; ".join(self.problems),)


class FieldProblem(ValueError):
    """Raised inside validators: ``problems`` are (path below the validated field, message)."""

    def __init__(self, problems: Iterable[tuple[tuple[str | int, ...], str]]) -> None:
        self.problems = list(problems)
        super().__init__("; ".join(message for _, message in self.problems))

    @classmethod
    def at(cls, path: tuple[str | int, ...], message: str) -> FieldProblem:
        return cls([(path, message)])


_MESSAGES = {
    "greater_than": "must be greater than {gt}",
    "greater_than_equal": "must be at least {ge}",
    "less_than": "must be less than {lt}",
    "less_than_equal": "must be at most {le}",
    "finite_number": "must be a finite number (not NaN or infinity)",
    "missing": "is required",
    "too_short": "needs at least {min_length} item(s)",
    "too_long": "takes at most {max_length} item(s)",
    "literal_error": "must be {expected}",
    "float_type": "must be a number (a boolean or a string is not one)",
    "int_type": "must be a whole number (a boolean or a string is not one)",
    "int_from_float": "must be a whole number",
    "bool_type": "must be true or false",
    "string_type": "must be a string",
    "list_type": "must be a list",
    "tuple_type": "must be a list",
    "dict_type": "must be a mapping",
    "model_type": "must be a mapping",
}


def format_path(path: Iterable[str | int]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def describe_value(value: Any) -> str:
    """A value as an error message may show it: its repr, cut to 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _strip_types(annotation: Any) -> list[Any]:
    """The classes an annotation may hold (through Optional, Union, Annotated, list, tuple)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _strip_types(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return [t for arg in typing.get_args(annotation) for t in _strip_types(arg)]
    return [annotation]


def _walk(model: type[BaseModel], loc: Sequence[str | int]) -> tuple[list[str | int], Any]:
    """Follow a pydantic error location through the models; drop union tags from the path.

    Returns the user-facing path and the innermost model class reached (for key hints).
    """
    path: list[str | int] = []
    current: Any = model
    for part in loc:
        classes = [
            c for c in _strip_types(current) if isinstance(c, type) and issubclass(c, BaseModel)
        ]
        if isinstance(part, str) and classes:
            owner = next((c for c in classes if part in c.model_fields), None)
            if owner is None:
                # A discriminated-union tag (e.g. "grid"): pick that member, hide the tag.
                tagged = [c for c in classes if _tag(c) == part]
                if tagged:
                    current = tagged[0]
                    continue
                path.append(part)
                current = None
                continue
            path.append(part)
            current = owner.model_fields[part].annotation
            continue
        path.append(part)
        args = typing.get_args(current) if current is not None else ()
        if isinstance(part, int) and args:
            current = (
                args[0] if typing.get_origin(current) is list else args[min(part, len(args) - 1)]
            )
        else:
            current = None
    return path, current


def _tag(model: type[BaseModel]) -> str | None:
    field = model.model_fields.get("kind")
    if field is None:
        return None
    args = typing.get_args(field.annotation)
    return args[0] if args else None


def _tags(union: Any) -> str:
    """The tags (``kind``) of a discriminated union's members, in its order."""
    members = [c for c in _strip_types(union) if isinstance(c, type) and issubclass(c, BaseModel)]
    return ", ".join(tag for member in members if (tag := _tag(member)))


def _owner(model: type[BaseModel], loc: Sequence[str | int]) -> type[BaseModel] | None:
    """The model class that holds the last key of ``loc`` (for listing valid keys)."""
    _, parent = _walk(model, loc[:-1])
    classes = [c for c in _strip_types(parent) if isinstance(c, type) and issubclass(c, BaseModel)]
    return classes[0] if classes else None


def _field_hint(owner: type[BaseModel] | None, key: Any) -> str:
    if owner is None or not isinstance(key, str) or key not in owner.model_fields:
        return ""
    description = owner.model_fields[key].description
    return f" ({description})" if description else ""


def problems(
    error: ValidationError, model: type[BaseModel], echo: bool = True
) -> list[tuple[list[str | int], str]]:
    """(path, message) per problem of a ValidationError raised while validating ``model``;
    ``echo``: name the refused value (not for a file a stranger may have written)."""
    found: list[tuple[list[str | int], str]] = []
    for item in _without_echoes(error.errors(include_url=False)):
        loc = list(item["loc"])
        path, reached = _walk(model, loc)
        nested = (item.get("ctx") or {}).get("error")
        if isinstance(nested, FieldProblem):
            found += [([*path, *sub], message) for sub, message in nested.problems]
            continue
        kind = item["type"]
        owner = _owner(model, loc) if loc else None
        key = loc[-1] if loc else None
        if kind == "extra_forbidden":
            valid = sorted(owner.model_fields) if owner else []
            close = difflib.get_close_matches(str(key), valid, n=1)
            suggestion = f"; did you mean {close[0]!r}?" if close else ""
            found.append((path, f"unknown key; valid keys here: {', '.join(valid)}{suggestion}"))
        elif kind == "union_tag_not_found":
            ctx = item.get("ctx", {})
            key_name = str(ctx.get("discriminator", "kind")).strip(chr(39))
            tags = _tags(reached)  # the union's own: a wind's kinds, a zone's shapes
            found.append((path, f"needs a {key_name} key" + (f", one of {tags}" if tags else "")))
        elif kind == "union_tag_invalid":
            ctx = item.get("ctx", {})
            found.append(
                (
                    path,
                    f"unknown {str(ctx.get('discriminator', 'kind')).strip(chr(39))} "
                    f"{ctx.get('tag')!r}; "
                    f"use one of {ctx.get('expected_tags')}",
                )
            )
        elif kind == "value_error":
            found.append((path, str(nested) if nested is not None else item["msg"]))
        else:
            template = _MESSAGES.get(kind)
            message = (
                template.format(**item.get("ctx", {}))
                if template
                else item["msg"][0].lower() + item["msg"][1:]
            )
            got = "" if kind == "missing" or not echo else f", got {describe_value(item['input'])}"
            found.append((path, f"{message}{got}{_field_hint(owner, key)}"))
    return found


def _without_echoes(items: list[Any]) -> list[Any]:
    """Pydantic counts a tuple's refused items as missing too ("needs at least 1 item" of
    ``hidden: [5000]``): drop that length error where an item below it has its own."""

    def below(inner: Any, outer: Any) -> bool:
        return (
            len(inner["loc"]) > len(outer["loc"])
            and inner["loc"][: len(outer["loc"])] == outer["loc"]
        )

    return [
        item
        for item in items
        if item["type"] != "too_short" or not any(below(other, item) for other in items)
    ]


def explain(error: ValidationError, model: type[BaseModel], echo: bool = True) -> list[str]:
    """One line per problem: ``path: what is wrong, got value (what the field means)``; without
    the value unless ``echo``."""
    return [f"{format_path(path)}: {message}" for path, message in problems(error, model, echo)]
