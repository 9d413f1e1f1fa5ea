"""One exception base: every error the package raises for an expected failure derives from
``ReactdslError`` (the command line catches that, not a list)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import reactdsl
from reactdsl.errors import ReactdslError

# control flow inside one module, never raised out of it
INTERNAL = {
    "reactdsl.control.native_core.NativeUnavailable",  # -> the Python controller is used
    "reactdsl.plan.planner.Reject",                     # a rejected tree extension
    "reactdsl.spec.yaml_loader._TooBig",                # -> a positioned SpecError
    "reactdsl.spec.yaml_loader._TooDeep",               # the same
}


def test_every_exception_class_derives_from_reactdsl_error() -> None:
    found = {}
    for info in pkgutil.walk_packages(reactdsl.__path__, "reactdsl."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, BaseException) \
                    and obj.__module__ == info.name:
                found[f"{info.name}.{name}"] = obj
    assert "reactdsl.spec.errors.SpecError" in found and len(found) > 10
    stray = sorted(k for k, c in found.items()
                   if not issubclass(c, ReactdslError) and k not in INTERNAL)
    assert not stray, stray
    assert INTERNAL <= set(found)  # the list names classes that exist
