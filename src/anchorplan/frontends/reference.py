"""The scenario file reference, generated from the models' own field descriptions."""

from __future__ import annotations

import re
import typing
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from anchorplan.models import DeviceModel, Scenario


def _strip_annotated(text: str) -> str:
    """``Annotated[float, Strict(), Gt(0)]`` → ``float``: constraints are in the description."""
    while (start := text.find("Annotated[")) >= 0:
        depth, comma, position = 0, -1, start + len("Annotated[")
        for position in range(position, len(text)):
            char = text[position]
            if char == "[" or char == "(":
                depth += 1
            elif char == "]" or char == ")":
                if depth == 0:
                    break
                depth -= 1
            elif char == "," and depth == 0 and comma < 0:
                comma = position
        inner = text[start + len("Annotated["): comma if comma >= 0 else position]
        text = text[:start] + inner + text[position + 1:]
    return text


def _type_name(annotation: Any) -> str:
    text = repr(annotation) if not isinstance(annotation, type) else annotation.__name__
    text = _strip_annotated(text)
    # the models' private modules (anchorplan.models._scenario., ._domain., ...) are noise to a reader
    text = re.sub(r"anchorplan\.models\._\w+\.", "", text.replace("typing.", ""))
    return text.replace("NoneType", "None").replace("|", "or")


def _nested_model(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for argument in typing.get_args(annotation):
        found = _nested_model(argument)
        if found is not None:
            return found
    return None


def _rows(model: type[BaseModel], prefix: str) -> list[tuple[str, str, str, str]]:
    rows = []
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        if info.default is not PydanticUndefined:
            default = repr(info.default)
        elif info.default_factory is not None:
            default = "(see below)" if _nested_model(info.annotation) else repr(info.default_factory())
        else:
            default = "required"
        rows.append((path, _type_name(info.annotation), default, (info.description or "").replace("|", "/")))
        nested = _nested_model(info.annotation)
        if nested is not None and nested is not DeviceModel:
            rows.extend(_rows(nested, f"{path}." if "tuple" not in _type_name(info.annotation) else f"{path}[i]."))
    return rows


def scenario_reference_markdown() -> str:
    """Markdown table of every scenario field: path, type, default, description with units."""
    lines = [
        "# Scenario file reference",
        "",
        "Generated from the models by `anchorplan reference`; every field, its type, its default",
        "and its meaning with units. An error message names fields by these paths.",
        "",
        "| field | type | default | description |",
        "| --- | --- | --- | --- |",
    ]
    lines += [f"| `{p}` | {t} | {d} | {desc} |" for p, t, d, desc in _rows(Scenario, "")]
    lines += ["", "## Device file (or inline device)", "", "| field | type | default | description |", "| --- | --- | --- | --- |"]
    lines += [f"| `{p}` | {t} | {d} | {desc} |" for p, t, d, desc in _rows(DeviceModel, "")]
    return "\n".join(lines) + "\n"
