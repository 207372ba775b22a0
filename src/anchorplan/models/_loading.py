"""Loading pydantic models from YAML with errors that name field, value and reason."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from anchorplan._errors import InputError

ModelT = TypeVar("ModelT", bound=BaseModel)


#: Largest input file read [bytes]: scenario, device and experiment files are a few kB.
MAX_FILE_BYTES = 16 * 2**20
#: Most nodes a document may expand to once its aliases are followed (a "billion laughs" file
#: of a few hundred bytes expands to ~10⁹), and most aliases it may use.
MAX_EXPANDED_NODES = 1_000_000
MAX_ALIASES = 10_000


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses duplicate keys and alias bombs, naming the lines."""

    def compose_document(self):  # type: ignore[no-untyped-def]
        node = super().compose_document()
        _check_expansion(node, self.name)
        return node

    def construct_mapping(self, node, deep=False):  # type: ignore[no-untyped-def]
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                first = seen.get(key)
                seen.setdefault(key, line)
            except TypeError:  # an unhashable key: the base class says so with its position
                break
            if first is not None:
                where = f"twice on line {line}" if first == line else f"at lines {first} and {line}"
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r} {where}", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: Any, name: str) -> None:
    """Refuse a node graph whose aliases expand it beyond :data:`MAX_EXPANDED_NODES`, or cycle."""
    sizes: dict[int, int] = {}
    on_path: set[int] = set()
    aliases = 0

    def size(node: Any) -> int:
        nonlocal aliases
        key = id(node)
        if key in sizes:
            aliases += 1
            if aliases > MAX_ALIASES:
                raise _expansion_error(f"the document uses more than {MAX_ALIASES:,} aliases", node)
            return sizes[key]
        if key in on_path:
            raise _expansion_error("an alias refers to a node that contains it (recursive)", node)
        on_path.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            total += sum(size(child) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            total += sum(size(k) + size(v) for k, v in node.value)
        on_path.discard(key)
        if total > MAX_EXPANDED_NODES:
            raise _expansion_error(f"the document expands to more than {MAX_EXPANDED_NODES:,} values through its aliases", node)
        sizes[key] = total
        return total

    if root is not None:
        import sys

        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 20_000))
        try:
            size(root)
        except RecursionError:
            raise _expansion_error("the document nests too deeply", root) from None
        finally:
            sys.setrecursionlimit(limit)


def _expansion_error(what: str, node: Any) -> yaml.MarkedYAMLError:
    return yaml.composer.ComposerError(None, None, what, node.start_mark)


def read_text(path: str | Path, what: str = "file") -> str:
    """The text of a UTF-8 file; anything else (missing, a folder, binary, another encoding,
    empty, too large) is one :class:`InputError` naming the file."""
    path = Path(path)
    if not path.exists():
        raise InputError(what, str(path), "no such file")
    if path.is_dir():
        raise InputError(what, str(path), "is a folder, not a file")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(what, str(path), f"is {size:,} bytes; input files are limited to {MAX_FILE_BYTES:,} bytes")
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(what, str(path), f"cannot be read: {exc.strerror or exc}") from None
    if not data.strip():
        raise InputError(what, str(path), "is empty")
    if b"\0" in data:
        raise InputError(what, str(path), "is a binary file, not text (YAML / CSV)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(what, str(path), f"is not UTF-8 text (byte {exc.start + 1}, line {line}); save it as UTF-8") from None
    return text


def read_yaml(path: str | Path) -> Any:
    """Parse a UTF-8 YAML file safely; every problem is one :class:`InputError` naming the file.

    Syntax errors name line and column; duplicate keys name both lines; documents whose aliases
    expand beyond :data:`MAX_EXPANDED_NODES` values (or recurse) are refused before they are built.
    """
    path = Path(path)
    text = read_text(path)
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        if str(exc.problem).startswith("duplicate key"):
            raise InputError("yaml", None, str(exc.problem), str(path)) from None
        raise InputError("yaml", None, f"does not parse at {where}: {exc.problem}", str(path)) from None
    except yaml.YAMLError as exc:
        raise InputError("yaml", None, f"does not parse: {exc}", str(path)) from None
    except RecursionError:
        raise InputError("yaml", None, "nests too deeply", str(path)) from None


def first_error(exc: ValidationError) -> InputError:
    """The first problem of a pydantic ``ValidationError`` as an :class:`InputError` (field path, value, reason)."""
    errors = exc.errors(include_url=False)
    # A misspelt key is also a missing one: "unknown key 'layout'" helps more than "layouts: required".
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    original = (err.get("ctx") or {}).get("error")
    if isinstance(original, InputError):  # validators that already know the full field path
        return InputError(original.field, original.value, original.reason)
    field = ".".join(str(p) for p in err["loc"]) or "(top level)"
    reason = err["msg"]
    if err["type"] == "extra_forbidden":
        reason = "unknown key (check its spelling and the documented fields)"
    value = err.get("input")
    if isinstance(value, (dict, list)) and err["type"] != "extra_forbidden":
        value = None
    return InputError(field, value, reason.removeprefix("Value error, "))


def validate_model(
    model: type[ModelT], data: Any, source: str = "", context: dict[str, Any] | None = None
) -> ModelT:
    """Validate ``data`` into ``model``; the first problem becomes one :class:`InputError`."""
    if data is not None and not isinstance(data, dict):
        raise InputError("(top level)", None, f"must be a mapping of fields, got {type(data).__name__}", source)
    try:
        return model.model_validate(data if data is not None else {}, context=context)
    except ValidationError as exc:
        error = first_error(exc)
        error.source = source
        raise InputError(error.field, error.value, error.reason, source) from None


def load_yaml_model(model: type[ModelT], path: str | Path) -> ModelT:
    """Read ``path`` as YAML and validate it into ``model``.

    Relative paths inside the file (device files, measurement CSVs) start at its folder.
    """
    path = Path(path)
    return validate_model(model, read_yaml(path), str(path), context={"base_dir": str(path.parent)})
