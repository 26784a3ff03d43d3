"""Carry a graded notebook's answers out of its kernel as data, and rebuild them in a clean process.

The grader (:mod:`icubwords_lib.course.grading`) runs a student's notebook in a kernel that the notebook
controls: a cell can replace ``course.check``, the check functions, the exercise table, ``json`` or
``print`` there. So no check runs in that kernel. Its last cell, :func:`export_answers`, writes the
chapter's answer variables and the variables their checks read into a folder, as data only; the
checks then run in a new Python process (:mod:`icubwords_lib.course.grading_clean`) that imports the
library afresh, rebuilds the values with :func:`load_namespace` and applies the checks there.

The format (``answers.json`` and ``arrays.npz`` in one folder, :data:`FORMAT`): ``answers.json`` is
``{"format": 1, "names": {NAME: VALUE, ...}}``, every notebook variable needed, and each VALUE is

* JSON ``null``, ``true``/``false``, an integer, a finite float or a string, as itself;
* ``{"$float": "nan" | "inf" | "-inf"}``; ``{"$list": [...]}``, ``{"$tuple": [...]}``,
  ``{"$dict": [[KEY, VALUE], ...]}`` (keys are values too); ``{"$slice": [START, STOP, STEP]}``
  (each an integer or null: ``network.WORD_UNITS`` is one);
* ``{"$array": "a0"}``: the array ``a0`` of ``arrays.npz`` (no object arrays: read without
  pickles), ``{"$scalar": "a1"}`` a numpy scalar stored as a 0-d array;
* ``{"$dataclass": "icubwords_lib.MODULE.CLASS", "fields": {...}}``: a dataclass of the library,
  rebuilt through its constructor (so its own checks run);
* ``{"$module": "numpy"}``; ``{"$object": "icubwords_lib.learning.network.step"}``: a module, or a function or
  class of an installed module, found again by its importable name;
* ``{"$function": {"source": "def f(...): ...", "defines": "f"}}``: a function written in the
  notebook, by its source (``inspect.getsource``); the notebook variables it reads are carried
  as names too, so helper functions and constants come along;
* ``{"$missing": "why"}``: a value that cannot be carried (a class or a callable object defined in
  the notebook, an open world, a generator, ...). Its check then says why.

Nothing is unpickled and no code is run to read the folder. Rebuilding a ``$function`` runs its
``def`` statement (its decorators and default values) in the clean process, and the check then
calls it there: what a function's body does when it is called is not contained (see the README,
"Grading runs student code").
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import math
import os
import textwrap
import types
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_json, read_npz

#: The version of the folder format written by :func:`export_answers`.
FORMAT = 1
#: How deeply values nest (lists in dicts in dataclasses ...) before one is refused as ``$missing``.
MAX_NESTING = 12
#: The most values one export carries (every list item, field and key counts).
MAX_VALUES = 200_000
#: Names of the files in the folder.
ANSWERS_FILE, ARRAYS_FILE = "answers.json", "arrays.npz"


class _Encoder:
    """Turns notebook variables into the JSON and arrays of the format (see the module's docstring)."""

    def __init__(self, namespace: Mapping[str, object]) -> None:
        self.namespace = namespace
        self.arrays: dict[str, np.ndarray] = {}
        self.names: dict[str, object] = {}
        self.count = 0

    def add_name(self, name: str) -> None:
        """Carry the notebook variable ``name`` (and, for a function, the variables it reads)."""
        if name in self.names or name not in self.namespace:
            return
        self.names[name] = {"$missing": "being carried"}  # a function may read itself
        self.names[name] = self.value(self.namespace[name], 0)

    def value(self, obj: object, depth: int) -> object:
        """The encoded form of ``obj``."""
        self.count += 1
        if self.count > MAX_VALUES:
            return {"$missing": f"more than {MAX_VALUES:,} values to carry"}
        if depth > MAX_NESTING:
            return {"$missing": f"nested more than {MAX_NESTING} levels deep"}
        if obj is None or isinstance(obj, bool | str):
            return obj
        if isinstance(obj, int):
            return int(obj)
        if isinstance(obj, float):
            return float(obj) if math.isfinite(obj) else {"$float": repr(float(obj))}
        if isinstance(obj, np.ndarray | np.generic):
            if np.asarray(obj).dtype.hasobject:
                return {"$missing": "a numpy array of Python objects"}
            key = f"a{len(self.arrays)}"
            self.arrays[key] = np.asarray(obj)
            return {"$scalar" if isinstance(obj, np.generic) else "$array": key}
        if isinstance(obj, list | tuple):
            kind = "$tuple" if isinstance(obj, tuple) else "$list"
            return {kind: [self.value(v, depth + 1) for v in obj]}
        if isinstance(obj, dict):
            return {"$dict": [[self.value(k, depth + 1), self.value(v, depth + 1)] for k, v in obj.items()]}
        if isinstance(obj, slice):
            parts = (obj.start, obj.stop, obj.step)
            if all(p is None or (isinstance(p, int) and not isinstance(p, bool)) for p in parts):
                return {"$slice": [None if p is None else int(p) for p in parts]}
            return {"$missing": "a slice of other things than whole numbers"}
        if isinstance(obj, types.ModuleType):
            return {"$module": obj.__name__}
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            return self.dataclass(obj, depth)
        if isinstance(obj, types.FunctionType) and obj.__module__ == "__main__":
            return self.function(obj)
        name = _importable_name(obj)
        if name is not None:
            return {"$object": name}
        return {"$missing": f"a {type(obj).__name__} (only data, modules and functions are carried)"}

    def dataclass(self, obj: Any, depth: int) -> object:
        """A library dataclass by its fields."""
        cls = type(obj)
        if not cls.__module__.startswith("icubwords_lib."):
            return {"$missing": f"a {cls.__name__} (only the library's dataclasses are carried)"}
        fields = {
            f.name: self.value(getattr(obj, f.name), depth + 1) for f in dataclasses.fields(obj) if f.init
        }
        return {"$dataclass": f"{cls.__module__}.{cls.__qualname__}", "fields": fields}

    def function(self, fn: types.FunctionType) -> object:
        """A notebook function by its source; the notebook variables it reads are carried too."""
        if fn.__closure__:
            return {"$missing": f"function {fn.__name__} is made inside another function (a closure)"}
        try:
            source = textwrap.dedent(inspect.getsource(fn))
        except (OSError, TypeError):
            return {"$missing": f"the source of function {fn.__name__} cannot be found"}
        if fn.__name__ == "<lambda>":
            source = _lambda_source(source)
            if source is None:
                return {"$missing": "the source of a lambda cannot be told apart from its line"}
        for name in sorted(_global_names(fn.__code__)):
            if fn.__globals__ is self.namespace:
                self.add_name(name)
        return {"$function": {"source": source, "defines": fn.__name__}}


def _global_names(code: types.CodeType) -> set[str]:
    """The global names a code object (and the functions and comprehensions inside it) may read."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def _lambda_source(source: str) -> str | None:
    """The ``lambda ...`` expression of a line holding exactly one lambda, else None."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return None
    lambdas = [node for node in ast.walk(tree) if isinstance(node, ast.Lambda)]
    if len(lambdas) != 1:
        return None
    return ast.get_source_segment(source, lambdas[0])


def _importable_name(obj: object) -> str | None:
    """``module.qualname`` for a function or class of an installed module (not the notebook's)."""
    module = getattr(obj, "__module__", None)
    qualname = getattr(obj, "__qualname__", None)
    if not isinstance(module, str) or not isinstance(qualname, str) or module == "__main__":
        return None
    if "<" in qualname or not callable(obj):
        return None
    return f"{module}.{qualname}"


def export_answers(
    namespace: Mapping[str, object], names: Iterable[str], folder: str | os.PathLike[str]
) -> None:
    """Write the notebook variables ``names`` (answers and the variables their checks read) into
    ``folder`` in the format of this module. Run by the last cell of a graded notebook; what it
    writes is only data, read by :func:`load_namespace` in the clean process."""
    encoder = _Encoder(namespace)
    for name in names:
        encoder.add_name(name)
    folder = Path(folder)
    np.savez(folder / ARRAYS_FILE, **encoder.arrays)
    import json

    (folder / ANSWERS_FILE).write_text(json.dumps({"format": FORMAT, "names": encoder.names}))


class _Decoder:
    """Rebuilds values from the format (the inverse of :class:`_Encoder`), in a fresh namespace."""

    def __init__(self, arrays: Mapping[str, np.ndarray], namespace: dict[str, object]) -> None:
        self.arrays = arrays
        self.namespace = namespace
        self.functions: list[tuple[str, dict]] = []

    def value(self, enc: object, where: str) -> object:
        """The value encoded as ``enc`` (at ``where``, for messages)."""
        if enc is None or isinstance(enc, bool | int | float | str):
            return enc
        if isinstance(enc, list) or not isinstance(enc, dict) or len(enc) not in (1, 2):
            raise InputError(f"{where}: not a value of the grading format")
        kind = next(iter(enc))
        body = enc[kind]
        if kind == "$float" and body in ("nan", "inf", "-inf"):
            return float(body)
        if kind in ("$list", "$tuple") and isinstance(body, list):
            items = [self.value(v, where) for v in body]
            return tuple(items) if kind == "$tuple" else items
        if kind == "$dict" and isinstance(body, list):
            out = {}
            for pair in body:
                if not (isinstance(pair, list) and len(pair) == 2):
                    raise InputError(f"{where}: a $dict item is not a [key, value] pair")
                key = self.value(pair[0], where)
                try:
                    out[key] = self.value(pair[1], where)
                except TypeError:
                    raise InputError(f"{where}: a $dict key is not hashable") from None
            return out
        if kind == "$slice" and isinstance(body, list) and len(body) == 3:
            if not all(p is None or (isinstance(p, int) and not isinstance(p, bool)) for p in body):
                raise InputError(f"{where}: a $slice holds other things than whole numbers or null")
            return slice(*body)
        if kind in ("$array", "$scalar") and isinstance(body, str):
            if body not in self.arrays:
                raise InputError(f"{where}: array {body!r} is not in {ARRAYS_FILE}")
            arr = self.arrays[body]
            return arr[()] if kind == "$scalar" else arr
        if kind == "$module" and isinstance(body, str):
            return _import(body, where)
        if kind == "$object" and isinstance(body, str):
            return _resolve(body, where)
        if kind == "$dataclass" and isinstance(body, str) and isinstance(enc.get("fields"), dict):
            return self.dataclass(body, enc["fields"], where)
        if kind == "$missing":
            return Missing(str(body))
        raise InputError(f"{where}: {kind!r} is not a value of the grading format")

    def dataclass(self, name: str, fields: dict, where: str) -> object:
        """A library dataclass, through its constructor."""
        if not name.startswith("icubwords_lib."):
            raise InputError(f"{where}: {name!r} is not a dataclass of the library")
        cls = _resolve(name, where)
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            raise InputError(f"{where}: {name!r} is not a dataclass")
        values = {k: self.value(v, where) for k, v in fields.items()}
        try:
            return cls(**values)
        except Exception as exc:  # the library's own checks of its dataclass, or a missing field
            raise InputError(f"{where}: {name} cannot be rebuilt ({type(exc).__name__}: {exc})") from None


class Missing:
    """A notebook value the grader could not carry to the clean process; a check of it says why."""

    def __init__(self, why: str) -> None:
        self.why = why

    def __repr__(self) -> str:
        return f"<not carried to the grader: {self.why}>"

    def __call__(self, *args: object, **kwargs: object) -> object:
        raise TypeError(f"the grader could not carry this answer: {self.why}")


def _import(name: str, where: str) -> types.ModuleType:
    try:
        return importlib.import_module(name)
    except Exception as exc:  # a module of the notebook's folder, or one that fails to import
        raise InputError(f"{where}: module {name!r} cannot be imported by the grader ({exc})") from None


def _resolve(name: str, where: str) -> object:
    """The object ``module.qualname`` (the longest importable module prefix, then attributes)."""
    parts = name.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            break
        return obj
    raise InputError(f"{where}: {name!r} cannot be found by the grader")


def load_namespace(folder: str | os.PathLike[str]) -> dict[str, object]:
    """The notebook variables written by :func:`export_answers` into ``folder``, rebuilt in a fresh
    namespace: data first, then every function's ``def`` run in that namespace (so functions see
    each other and the carried constants, as in the notebook). A variable that cannot be rebuilt
    becomes a :class:`Missing` saying why; InputError for a folder not in the format."""
    folder = Path(folder)
    doc = read_json(folder / ANSWERS_FILE, "graded answers")
    if not (isinstance(doc, dict) and doc.get("format") == FORMAT and isinstance(doc.get("names"), dict)):
        raise InputError(f"graded answers in {str(folder)!r} are not in the grading format {FORMAT}")
    arrays = read_npz(folder / ARRAYS_FILE, "graded arrays")
    namespace: dict[str, object] = {"__name__": "__student__", "__builtins__": __builtins__}
    decoder = _Decoder(arrays, namespace)
    functions = {}
    for name, enc in doc["names"].items():
        if isinstance(enc, dict) and set(enc) == {"$function"}:
            functions[name] = enc["$function"]
            continue
        try:
            namespace[name] = decoder.value(enc, f"variable {name}")
        except InputError as exc:
            namespace[name] = Missing(str(exc))
    for name, fn in functions.items():
        namespace[name] = _define(fn, namespace, name)
    return namespace


def _define(fn: object, namespace: dict[str, object], name: str) -> object:
    """Run a carried function's definition in ``namespace``; the function, or Missing."""
    if not (
        isinstance(fn, dict) and isinstance(fn.get("source"), str) and isinstance(fn.get("defines"), str)
    ):
        return Missing(f"variable {name}: not a function of the grading format")
    source, defines = fn["source"], fn["defines"]
    try:
        code = compile(source, f"<notebook function {name}>", "eval" if defines == "<lambda>" else "exec")
        if defines == "<lambda>":
            return eval(code, namespace)  # noqa: S307 - the student's own lambda, the answer being graded
        exec(code, namespace)  # noqa: S102 - the student's own def, the answer being graded
        return namespace[defines]
    except Exception as exc:  # a def that fails to rebuild outside the notebook
        return Missing(
            f"function {name} cannot be rebuilt outside the notebook ({type(exc).__name__}: {exc})"
        )
