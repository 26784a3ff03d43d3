"""Is a student's answer their own work? Detect an answer that is, or calls, the library's own answer.

A "your task" exercise asks for a piece of the model that the library already has
(``vision.roundness``, ``network.step``, ``bptt.hidden_net_input_gradient``, ...). Each check
names those library objects (and the attributes that hold the answer, such as
``OpenLoopTrial.label_track``) and refuses, in one line, an answer that uses them.

What is detected (:func:`library_use`), without running the student's code:

* the library's object itself, through any alias (``my_step = network.step``,
  ``from icubwords_lib.sim.vision import roundness as r``), and what wraps it:
  ``functools.partial``, ``functools.wraps`` / ``lru_cache`` (``__wrapped__``), bound methods,
  ``staticmethod``, ``numpy.vectorize``, a callable object whose ``__call__`` is one of these,
  and a copy of its code object (``types.FunctionType(network.step.__code__, ...)``);
* a function (``def``, ``lambda``, nested functions, comprehensions) that calls or reads the
  library's object: its bytecode is read, every global name and ``name.attr.attr`` chain is
  resolved in the function's globals (and closure cells, default arguments); a helper function
  it uses is read the same way (depth up to 8); so are names it imports inside its body
  (``from icubwords_lib.sim.vision import roundness``), attributes of objects not known before the
  call (``run.label_track``, ``v.roundness`` after ``import icubwords_lib.sim.vision as v``), and
  a name written out as a string where the code reads an attribute by name
  (``getattr(obj, "name")``, ``vars(obj)["name"]``, ``obj.__dict__["name"]``, ``globals()["name"]``).

What is not detected: a name built at run time (``getattr(vision, "round" + "ness")``, ``eval``,
``exec``), the library's code copied out as text into the student's own function, and the
library's answer reached through a library function that is not on the exercise's list. Library
functions the answer may use (``network.sigmoid``, ``vision.focal_px``, ``network.step`` inside
the control loop of 3.3) are not on the lists. Helper functions of the library (``icubwords_lib.*``)
are not read further, so a worked solution that uses ``network.step`` is not refused for 3.3.
"""

from __future__ import annotations

import dis
import functools
import inspect
import os
import sys
import types
from collections.abc import Iterable, Iterator, Sequence

import numpy as np

#: How deep helper functions of the student's are followed.
MAX_DEPTH = 8

#: Instructions that load a name from the globals (or builtins) of a function.
_GLOBAL_LOADS = {"LOAD_GLOBAL", "LOAD_NAME"}
#: Instructions that read an attribute of the object on the stack.
_ATTR_LOADS = {"LOAD_ATTR", "LOAD_METHOD"}
#: Instructions that read a closure cell.
_DEREF_LOADS = {"LOAD_DEREF", "LOAD_CLASSDEREF"}

_UNKNOWN = object()


def qualified_name(obj: object) -> str:
    """``module.name`` of a library object (``icubwords_lib.sim.vision.roundness``), or its name."""
    if isinstance(obj, str):
        return f"attribute .{obj}"
    if isinstance(obj, property) and obj.fget is not None:
        return qualified_name(obj.fget)
    module = getattr(obj, "__module__", None) or ""
    name = getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None) or repr(obj)
    return f"{module}.{name}" if module else name


def _unwrapped(fn: object) -> Iterator[object]:
    """``fn`` and every object it wraps (partial, __wrapped__, bound method, vectorize, __call__)."""
    seen: set[int] = set()
    todo = [fn]
    while todo:
        obj = todo.pop()
        if id(obj) in seen or len(seen) > 64:
            continue
        seen.add(id(obj))
        yield obj
        if isinstance(obj, functools.partial):
            todo.append(obj.func)
        if isinstance(obj, staticmethod | classmethod):
            todo.append(obj.__func__)
        if isinstance(obj, types.MethodType):
            todo.append(obj.__func__)
        if isinstance(obj, np.vectorize):
            todo.append(obj.pyfunc)
        wrapped = _static(obj, "__wrapped__")
        if wrapped is not _UNKNOWN:
            todo.append(wrapped)
        if not isinstance(obj, type | types.FunctionType | types.BuiltinFunctionType | types.MethodType):
            call = _static(type(obj), "__call__")
            if isinstance(call, types.FunctionType | staticmethod | classmethod):
                todo.append(call)


def _static(obj: object, name: str) -> object:
    """``obj.name`` without running a property or ``__getattr__``; :data:`_UNKNOWN` if absent."""
    try:
        return inspect.getattr_static(obj, name)
    except (AttributeError, TypeError):
        return _UNKNOWN
    except Exception:  # a student's object may do anything: treat it as unknown, never raise
        return _UNKNOWN


def _is_library_object(obj: object, library: Sequence[object]) -> object | None:
    """The library object that ``obj`` is (identity, or the same code object), or None."""
    for lib in library:
        if isinstance(lib, str):
            continue
        if obj is lib:
            return lib
        code = getattr(obj, "__code__", None)
        if code is not None and code is getattr(lib, "__code__", None):
            return lib
    return None


def _library_names(library: Sequence[object]) -> dict[str, object]:
    """The names by which code can reach each library object: its ``__name__``, or the attribute."""
    names: dict[str, object] = {}
    for lib in library:
        if isinstance(lib, property):
            lib_fn = lib.fget
            name = getattr(lib_fn, "__name__", None)
        else:
            name = lib if isinstance(lib, str) else getattr(lib, "__name__", None)
        if isinstance(name, str):
            names[name] = lib
    return names


def _code_objects(code: types.CodeType) -> Iterator[types.CodeType]:
    """``code`` and every code object nested in it (lambdas, inner functions, comprehensions)."""
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_objects(const)


def _is_library_module(obj: object) -> bool:
    """True for an object defined in the library (``icubwords_lib``): its code is not read further."""
    module = obj.__name__ if isinstance(obj, types.ModuleType) else getattr(obj, "__module__", "")
    return isinstance(module, str) and (module == "icubwords_lib" or module.startswith("icubwords_lib."))


def _is_students(obj: types.FunctionType, top: object) -> bool:
    """True for a function whose code is the student's: defined in the notebook (the top answer's
    globals, or ``__main__``) or in a module outside the installed packages and the library."""
    if obj.__globals__ is getattr(top, "__globals__", None) or obj.__module__ in ("__main__", None):
        return True
    if _is_library_module(obj):
        return False
    module = sys.modules.get(obj.__module__ or "")
    path = getattr(module, "__file__", None)
    if not isinstance(path, str):
        return False
    installed = {sys.prefix, sys.base_prefix, sys.exec_prefix}
    return not any(os.path.abspath(path).startswith(os.path.abspath(p) + os.sep) for p in installed)


#: What reaches an attribute by a name written as a string: ``getattr(obj, "name")``,
#: ``vars(obj)["name"]``, ``globals()["name"]``; and the attributes that do the same
#: (``obj.__dict__["name"]``, ``obj.__getattribute__("name")``).
_BY_NAME: tuple[object, ...] = (getattr, vars, globals, locals)
_BY_NAME_ATTRS: frozenset[str] = frozenset({"__dict__", "__getattribute__", "__getattr__"})


def _referenced(fn: types.FunctionType) -> tuple[list[object], list[str]]:
    """What the function's code reaches: resolved objects, and names it could not resolve."""
    objects: list[object] = []
    unresolved: list[str] = []
    globals_ = fn.__globals__
    builtins_ = globals_.get("__builtins__", {})
    if isinstance(builtins_, types.ModuleType):
        builtins_ = vars(builtins_)
    cells = dict(zip(fn.__code__.co_freevars, fn.__closure__ or (), strict=False))
    for value in (*(fn.__defaults__ or ()), *(fn.__kwdefaults__ or {}).values()):
        objects.append(value)
    for cell in cells.values():
        try:
            objects.append(cell.cell_contents)
        except ValueError:  # an empty cell
            pass
    for code in _code_objects(fn.__code__):
        current: object = _UNKNOWN
        uses_getattr = False
        for ins in dis.get_instructions(code):
            name = ins.argval if isinstance(ins.argval, str) else None
            if ins.opname in _GLOBAL_LOADS and name is not None:
                if name in globals_:
                    current = globals_[name]
                elif name in builtins_:
                    current = builtins_[name]
                else:
                    current, _ = _UNKNOWN, unresolved.append(name)
                uses_getattr = uses_getattr or any(current is f for f in _BY_NAME)
            elif ins.opname in _DEREF_LOADS and name is not None and code is fn.__code__:
                try:
                    current = cells[name].cell_contents if name in cells else _UNKNOWN
                except ValueError:  # an empty cell
                    current = _UNKNOWN
            elif ins.opname in _ATTR_LOADS and name is not None:
                uses_getattr = uses_getattr or name in _BY_NAME_ATTRS
                if isinstance(current, types.ModuleType | type):
                    current = _static(current, name)
                    if current is _UNKNOWN:
                        unresolved.append(name)
                else:
                    current, _ = _UNKNOWN, unresolved.append(name)
            elif ins.opname == "IMPORT_FROM" and name is not None:
                current, _ = _UNKNOWN, unresolved.append(name)
            else:
                current = _UNKNOWN
                continue
            if current is not _UNKNOWN:
                objects.append(current)
        if uses_getattr:  # getattr(obj, "name"), vars(obj)["name"]: the name written out as a constant
            unresolved.extend(c for c in code.co_consts if isinstance(c, str) and c.isidentifier())
    return objects, unresolved


def library_use(fn: object, library: Sequence[object]) -> tuple[str, object] | None:
    """How a student's answer ``fn`` uses one of the ``library`` objects, or None if it does not.

    ``library`` holds the library's objects that give the answer: functions, classes, and
    properties (``vars(OpenLoopTrial)["label_track"]``: any attribute of that name is refused).
    Returns ``("is", obj)`` when the answer is the library's object (or wraps it directly),
    ``("calls", obj)`` when its code uses it.
    Never raises and never runs the student's code (see the module docstring for what it finds).
    """
    try:
        return _library_use(fn, library)
    except Exception:  # a student's object may defeat any introspection: then nothing is detected
        return None


def _library_use(fn: object, library: Sequence[object]) -> tuple[str, object] | None:
    for obj in _unwrapped(fn):
        lib = _is_library_object(obj, library)
        if lib is not None:
            return "is", lib
    names = _library_names(library)
    seen: set[int] = set()

    def visit(objs: Iterable[object], depth: int) -> object | None:
        for top in objs:
            for obj in _unwrapped(top):
                lib = _is_library_object(obj, library)
                if lib is not None:
                    return lib
                if not isinstance(obj, types.FunctionType) or id(obj) in seen or depth > MAX_DEPTH:
                    continue
                if depth > 0 and not _is_students(obj, fn):
                    continue
                seen.add(id(obj))
                found, unresolved = _referenced(obj)
                for name in unresolved:
                    if name in names:
                        return names[name]
                hit = visit(found, depth + 1)
                if hit is not None:
                    return hit
        return None

    hit = visit([fn], 0)
    return None if hit is None else ("calls", hit)


def refusal(fn: object, library: Sequence[object]) -> str | None:
    """The one-line reason to refuse ``fn`` as the student's own work, or None to check it.

    ``"use your own code: this is the library's function icubwords_lib.sim.vision.roundness"``, or
    ``"use your own code: your function calls the library's icubwords_lib.sim.vision.roundness, which
    gives the answer"`` (``reads`` for a property such as ``OpenLoopTrial.label_track``).
    """
    use = library_use(fn, library)
    if use is None:
        return None
    how, lib = use
    name = qualified_name(lib)
    if how == "is":
        kind = "class" if isinstance(lib, type) else "function"
        return f"use your own code: this is the library's {kind} {name}"
    verb = "reads" if isinstance(lib, property | str) else "calls"
    return f"use your own code: your function {verb} the library's {name}, which gives the answer"
