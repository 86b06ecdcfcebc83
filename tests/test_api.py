"""House rules: every public name is documented and unknown keywords are rejected."""

import importlib
import inspect
import pkgutil

import resvib

MODULES = [m.name for m in pkgutil.walk_packages(resvib.__path__, "resvib.")
           if not m.name.startswith("resvib.generated")]


def test_every_public_name_has_a_docstring():
    missing = []
    for name in MODULES:
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", []):
            obj = getattr(module, attr)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and not inspect.getdoc(obj):
                missing.append(f"{name}.{attr}")
    assert not missing, missing


def test_modules_declare_all():
    lacking = [name for name in MODULES
               if not name.endswith("__main__") and not hasattr(importlib.import_module(name),
                                                               "__all__")]
    assert not lacking, lacking
