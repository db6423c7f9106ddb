"""Pydantic validation errors as :class:`pkm_ked.errors.ModelIssue` at YAML positions.

Each pydantic error's ``loc`` is walked through the YAML tree (:meth:`Document.node`) to find
the node's line and column; union tags in ``loc`` (the joint ``type``, the section
``shape``) are not keys of the file and are skipped.
"""

from __future__ import annotations

import difflib
import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import ModelIssue
from .yaml_io import Document, format_path

__all__ = ["validation_issues"]


def _clip(value: Any, n: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= n else text[:n - 3] + "..."


def _allowed_keys(doc: Document, root: type[BaseModel], path: tuple) -> list[str]:
    """The keys allowed in the mapping at ``path`` (file keys only), found by walking the
    schema's types alongside the YAML data; a union is narrowed by the node's type/shape."""
    tp: Any = root
    node = doc.data
    for p in path:
        tp = _step(tp, p)
        node = node[p] if isinstance(node, (dict, list)) and _has(node, p) else None
        if tp is None:
            return []
    models = _models(tp)
    if len(models) > 1 and isinstance(node, dict):
        for tag in ("type", "shape"):
            if tag in node:
                narrowed = [m for m in models if tag in m.model_fields
                            and node[tag] in typing.get_args(m.model_fields[tag].annotation)]
                models = narrowed or models
    keys: list[str] = []
    for m in models:
        keys += [k for k in m.model_fields if k not in keys]
    return keys


def _has(node, p) -> bool:
    if isinstance(node, dict):
        return p in node
    return isinstance(p, int) and 0 <= p < len(node)


def _models(tp) -> list[type[BaseModel]]:
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    out = []
    for a in typing.get_args(tp):
        out += [m for m in _models(a) if m not in out]
    return out


def _step(tp, key):
    """Type of ``tp[key]``: model field, list item, tuple item, dict value, union member."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _step(typing.get_args(tp)[0], key)
    if origin is typing.Union or origin is types.UnionType:
        for a in typing.get_args(tp):
            if a is type(None):
                continue
            r = _step(a, key)
            if r is not None:
                return r
        return None
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        f = tp.model_fields.get(key) if isinstance(key, str) else None
        return None if f is None else f.annotation
    if origin in (list, tuple):
        args = typing.get_args(tp)
        return args[0] if args else None
    if origin is dict:
        args = typing.get_args(tp)
        return args[1] if len(args) == 2 else None
    return None


_EXPECTED = {
    "missing": "this key",
    "float_type": "a number", "float_parsing": "a number",
    "int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
    "string_type": "a string", "bool_type": "true or false", "bool_parsing": "true or false",
    "dict_type": "a mapping (key: value)", "model_type": "a mapping (key: value)",
    "model_attributes_type": "a mapping (key: value)",
    "list_type": "a list", "tuple_type": "a list",
}


def _one(doc: Document, root: type[BaseModel], err: dict) -> ModelIssue:
    loc = tuple(err.get("loc", ()))
    typ = err.get("type", "")
    ctx = err.get("ctx") or {}
    node, _, used = doc.node(loc)
    path = used
    message = err.get("msg", "invalid value")
    expected = ctx.get("expected") or _EXPECTED.get(typ)
    hint = ctx.get("hint") or None
    got = ctx.get("got") or _clip(node if used == loc else err.get("input"))
    if typ == "missing" and loc and isinstance(loc[-1], int):
        line, col = doc.locate(loc)
        message = "too few items"
        expected = f"a list of at least {loc[-1] + 1} items (a vector has 3)"
        got = f"{len(node) if isinstance(node, list) else 0} items: {_clip(node)}"
    elif typ == "missing":
        key = loc[-1] if loc else "?"
        line, col = doc.locate(loc)
        path = used + (key,)
        message = f"missing required key {key!r}"
        expected = f"a key {key!r} here"
        got = "no such key"
    elif typ == "extra_forbidden":
        key = loc[-1] if loc else "?"
        line, col = doc.key_line(loc)
        allowed = _allowed_keys(doc, root, used[:-1])
        message = f"unknown key {key!r}"
        expected = "one of: " + ", ".join(allowed) if allowed else "no other key"
        got = repr(key)
        close = difflib.get_close_matches(str(key), allowed, n=1)
        hint = f"did you mean {close[0]!r}?" if close else hint
    else:
        line, col = doc.locate(loc)
        if typ == "literal_error":
            expected = ctx.get("expected")
            message = "not an allowed value"
        elif typ == "union_tag_invalid":
            d = str(ctx.get("discriminator", "type")).strip("'")
            path = used + (d,)
            line, col = doc.locate(path)
            message = f"unknown {d}"
            expected = "one of " + str(ctx.get("expected_tags", ""))
            got = repr(ctx.get("tag"))
        elif typ == "union_tag_not_found":
            d = str(ctx.get("discriminator", "type")).strip("'")
            message = f"missing key {d!r}"
            expected = f"a key {d!r}"
            got = "no such key"
        elif typ in ("too_short", "too_long"):
            n_min, n_max = ctx.get("min_length"), ctx.get("max_length")
            if typ == "too_short":
                expected = f"a list of at least {n_min} items"
            else:
                expected = f"a list of at most {n_max} items" + (" (a vector has 3)"
                                                                 if n_max == 3 else "")
            got = f"{ctx.get('actual_length')} items: {_clip(node)}"
            message = "wrong number of items"
        elif typ in _EXPECTED:
            message = f"wrong type: {_EXPECTED[typ]} expected"
        elif typ in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
            expected = message.replace("Input should be ", "")
    return ModelIssue(message=message, path=format_path(path), file=doc.file, line=line,
                      column=col, expected=expected, got=got, hint=hint)


def validation_issues(doc: Document, root: type[BaseModel], err: ValidationError) -> list[ModelIssue]:
    """Every error of ``err`` as a ModelIssue, in file order."""
    issues = [_one(doc, root, e) for e in err.errors(include_url=False)]
    issues.sort(key=lambda i: (i.line or 0, i.column or 0))
    return issues
