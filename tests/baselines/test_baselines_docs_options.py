"""The keyword tables of docs/baselines.md state the constructors' own defaults.

The constructor signatures are where a keyword and its default are defined; the docs' tables are
checked against them here, value by value, so that a changed default cannot leave the docs behind.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

import baselines

DOCS = Path(__file__).resolve().parents[2] / "docs" / "baselines.md"


def signature_defaults(cls: type) -> dict[str, object]:
    """Every keyword default along the class's bases (the subclass's own default wins)."""
    out: dict[str, object] = {}
    for klass in reversed(cls.__mro__):
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        for param in inspect.signature(init).parameters.values():
            if param.default is not inspect.Parameter.empty:
                out[param.name] = param.default
    return out


def _table(heading: str) -> list[list[str]]:
    text = DOCS.read_text()
    start = text.index(heading)
    rows = []
    for line in text[start:].splitlines()[1:]:
        if line.startswith("## ") or line.startswith("### "):
            break
        if line.startswith("| `") or line.startswith("| WQMIX") or line.startswith("| `Q"):
            rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def _names(cell: str) -> list[str]:
    cell = re.sub(r"\([^)]*\)", "", cell)  # aliases and notes in parentheses
    return re.findall(r"`([a-z_0-9/]+)`", cell)


def _values(cell: str) -> list[str]:
    cell = re.sub(r"\([^)]*\)", "", cell).strip()
    return [v.strip() for v in re.split(r",\s(?=\S)|\s/\s", cell) if v.strip()]


def _matches(text: str, value: object) -> bool:
    text = text.strip("`").replace(",", "")
    if isinstance(value, bool) or value is None:
        return text == str(value)
    if isinstance(value, str):
        return text.strip('"') == value
    try:
        return float(text) == float(value)
    except ValueError:
        return False


def test_the_value_based_keyword_table_states_the_defaults():
    defaults = signature_defaults(baselines.QMIX)
    checked = 0
    for row in _table("## The tricks as keywords"):
        names, values = _names(row[0]), _values(row[1])
        if len(names) != len(values):
            continue  # a row describing one setting in words
        for name, text in zip(names, values):
            if name in defaults:
                assert _matches(text, defaults[name]), (
                    f"docs/baselines.md: {name} = {text}, the constructor's default is {defaults[name]!r}"
                )
                checked += 1
    assert checked >= 20


@pytest.mark.parametrize("label, cls", [("`Qatten`", baselines.Qatten), ("`QPLEX`", baselines.QPLEX), ("WQMIX", baselines.OWQMIX)])
def test_the_mixer_keyword_table_states_the_defaults(label, cls):
    defaults = signature_defaults(cls)
    checked = 0
    for row in _table("### Qatten, QPLEX and WQMIX keywords"):
        if row[0] != label:
            continue
        names = [n.split("/")[0] for n in _names(row[1])]
        values = _values(row[2])
        if len(names) != len(values):
            continue
        for name, text in zip(names, values):
            if name in defaults:
                assert _matches(text, defaults[name]), f"docs/baselines.md ({label}): {name} = {text}, the default is {defaults[name]!r}"
                checked += 1
    assert checked >= 3
