"""Bundled YAML files (scenarios, experiments) that load by name or by path alike."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Generic, TypeVar

from pydantic import BaseModel

from anchorplan._errors import InputError, UnknownNameError
from anchorplan.models._loading import load_yaml_model, read_yaml, validate_model

ModelT = TypeVar("ModelT", bound=BaseModel)


@dataclass(frozen=True)
class BundledFiles(Generic[ModelT]):
    """The YAML files of ``anchorplan/data/<folder>/``, validated into ``model``.

    Attributes
    ----------
    folder : str
        Sub-folder of ``anchorplan/data``.
    kind : str
        What a file is, for messages ("example scenario").
    model : pydantic model class
    """

    folder: str
    kind: str
    model: type[ModelT]

    def _root(self):
        return resources.files("anchorplan") / "data" / self.folder

    def names(self) -> list[str]:
        """Names of the bundled files, without ``.yaml``."""
        return sorted(e.name.removesuffix(".yaml") for e in self._root().iterdir() if e.name.endswith(".yaml"))

    def text(self, name: str) -> str:
        """YAML text of a bundled file."""
        if name not in self.names():
            raise UnknownNameError(self.kind, name, self.names())
        return (self._root() / f"{name}.yaml").read_text(encoding="utf-8")

    def load(self, source: str | Path) -> ModelT:
        """Validate a YAML file, or a bundled one by name; relative paths inside start at its folder.

        Raises
        ------
        InputError
            Naming the file, field, value and reason; nothing has run.
        """
        path = Path(source)
        if path.suffix.lower() in (".yaml", ".yml") or path.exists():
            if not path.exists():
                raise InputError(self.kind, str(source), "no such file")
            return load_yaml_model(self.model, path)
        if str(source) in self.names():
            with resources.as_file(self._root() / f"{source}.yaml") as file:
                return validate_model(self.model, read_yaml(file), f"{source}.yaml", context={"base_dir": str(file.parent)})
        raise InputError(self.kind, str(source), f"neither a file nor a bundled {self.kind} ({', '.join(self.names())})")
