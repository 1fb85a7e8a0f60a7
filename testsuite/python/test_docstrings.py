"""Every public module, class, function and method of cellflow has a docstring,
and every public module has a page in the API reference (doc/sphinx/api).

Public: a name without a leading underscore, in a module whose dotted path has
no component with one (so ``cellflow._espresso`` and the extension
``cellflow._cellflow`` are skipped). A module's public names are its
``__all__`` when it has one, otherwise the names without a leading underscore
that the module defines itself: the rule autodoc follows for the API
reference. Only objects defined in cellflow are checked (not numpy's,
scipy's, ...); a class of a private cellflow module counts when a public
``__all__`` re-exports it (``cellflow.SimulationError`` from the extension).
Methods and properties are the ones a class defines itself; inherited ones
are checked on their own class, and those inherited from outside cellflow
(``Exception``, ...) are not checked. The docstring that ``@dataclass``
makes up from the signature does not count.
"""

import dataclasses
import importlib
import inspect
import os
import pkgutil

import pytest

import cellflow

SOURCE_DIR = os.environ.get("CELLFLOW_SOURCE_DIR",
                            os.path.join(os.path.dirname(__file__), "..", ".."))
API_DIR = os.path.join(SOURCE_DIR, "doc", "sphinx", "api")


def _is_public(dotted):
    return not any(part.startswith("_") for part in dotted.split("."))


def _reraise(name):
    raise  # a subpackage that fails to import is an error, not a module less to check


def public_modules():
    """The names of cellflow and of its public submodules, sorted."""
    names = ["cellflow"]
    for info in pkgutil.walk_packages(cellflow.__path__, "cellflow.", onerror=_reraise):
        if _is_public(info.name):
            names.append(info.name)
    return sorted(names)


def _ours(obj):
    return (getattr(obj, "__module__", None) or "").split(".")[0] == "cellflow"


def _public_members(module):
    """(name, object) of the module's public classes and functions from cellflow:
    those in ``__all__``, or without one those defined in the module itself
    (what autodoc documents on the module's page)."""
    names = getattr(module, "__all__", None)
    exported = names is not None
    if not exported:
        names = [n for n in vars(module) if not n.startswith("_")]
    for name in names:
        obj = getattr(module, name)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)) or not _ours(obj):
            continue
        if exported or obj.__module__ == module.__name__:
            yield name, obj


def _has_doc(obj):
    doc = obj.__doc__
    if isinstance(obj, property) and not doc:
        doc = getattr(obj.fget, "__doc__", None)
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj) and doc and \
            doc.startswith(obj.__name__ + "("):
        return False  # made up by @dataclass
    return bool(doc and doc.strip())


def _class_members(cls):
    """(name, member) of the public methods and properties the class defines itself."""
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        if inspect.isfunction(member) or isinstance(member, property):
            yield name, member


def missing_docstrings():
    """Dotted names of the public objects without a docstring."""
    missing = []
    seen = set()
    for modname in public_modules():
        module = importlib.import_module(modname)
        if not _has_doc(module):
            missing.append(modname)
        for name, obj in _public_members(module):
            if id(obj) in seen:  # re-exported: checked once
                continue
            seen.add(id(obj))
            # named where it is defined, or where it is exported if that is private
            where = f"{obj.__module__}.{obj.__qualname__}" if _is_public(obj.__module__) \
                else f"{modname}.{name}"
            if not _has_doc(obj):
                missing.append(where)
            if inspect.isclass(obj):
                for member_name, member in _class_members(obj):
                    if not _has_doc(member):
                        missing.append(f"{where}.{member_name}")
    return sorted(missing)


def test_public_modules_found():
    modules = public_modules()
    # a broken walk (e.g. an import error swallowed) would make the next test vacuous
    assert {"cellflow", "cellflow.lb", "cellflow.oif", "cellflow.oif.meshes"} <= set(modules)
    assert not any("_espresso" in m or "_cellflow" in m for m in modules)


def test_every_public_object_has_a_docstring():
    missing = missing_docstrings()
    if missing:
        print("Public names without a docstring:\n  " + "\n  ".join(missing))
    assert not missing, f"{len(missing)} public names without a docstring: {', '.join(missing)}"


def test_every_public_module_has_an_api_page():
    if not os.path.isdir(API_DIR):
        pytest.skip(f"{API_DIR} not found")
    pages = {os.path.splitext(f)[0] for f in os.listdir(API_DIR) if f.endswith(".rst")}
    lacking = [m for m in public_modules() if m not in pages]
    if lacking:
        print("Modules without a page in doc/sphinx/api:\n  " + "\n  ".join(lacking))
    assert not lacking, (f"add doc/sphinx/api/<module>.rst (a title and "
                         f"'.. automodule:: <module>') for: {', '.join(lacking)}")
    stale = sorted(pages - set(public_modules()) - {"index"})
    assert not stale, f"API pages of modules that do not exist: {', '.join(stale)}"
