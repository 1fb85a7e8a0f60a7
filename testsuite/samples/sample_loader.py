"""Imports a sample script as a module (samples are scripts, not a package)."""

import importlib.util
import os

SAMPLES = os.path.join(os.environ.get("CELLFLOW_SOURCE_DIR",
                                      os.path.join(os.path.dirname(__file__), "..", "..")),
                       "samples")


def load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(SAMPLES, name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
