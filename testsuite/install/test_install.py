"""`cmake --install` into a temporary prefix: the installed tree runs on its own.

Checks what a user of an installed CellFlow relies on: the launcher finds the
installed package (not the build tree, not PYTHONPATH), a sample runs from
the installed samples folder, the ESPResSo layer is reachable, the tree can
be moved (the launcher locates the package relative to itself), and no path
into the build folder is left in any installed file.
"""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

BUILD = pathlib.Path(os.environ.get("CELLFLOW_BUILD_DIR", ""))
pytestmark = pytest.mark.skipif(not (BUILD / "cmake_install.cmake").is_file(),
                                reason="CELLFLOW_BUILD_DIR does not name a configured build folder")


def clean_env():
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["OMP_NUM_THREADS"] = "1"
    return env


def run(args, cwd):
    return subprocess.run([str(a) for a in args], cwd=cwd, env=clean_env(), check=True,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    root = tmp_path_factory.mktemp("prefix")
    subprocess.run(["cmake", "--install", str(BUILD), "--prefix", str(root)], check=True,
                   capture_output=True, timeout=300)
    return root


def package_dirs(root):
    return sorted(root.glob("lib*/python3*/dist-packages/cellflow"))


def test_layout(prefix):
    assert (prefix / "bin" / "cellflow").stat().st_mode & 0o111, "launcher not executable"
    (package,) = package_dirs(prefix)
    assert list(package.glob("_cellflow*.so")), "extension module not installed"
    assert (package / "oif" / "cell.py").is_file()
    assert (package / "_espresso" / "espressomd" / "__init__.py").is_file()
    assert (prefix / "share" / "cellflow" / "samples" / "shear_flow.py").is_file()
    assert (prefix / "share" / "doc" / "cellflow" / "lb.md").is_file()


def test_no_build_paths_leak(prefix):
    needle = str(BUILD.resolve()).encode()
    leaks = [str(p.relative_to(prefix)) for p in prefix.rglob("*")
             if p.is_file() and needle in p.read_bytes()]
    assert not leaks, f"installed files that name the build folder {needle.decode()}: {leaks}"


def check_runs(root, workdir):
    (package,) = package_dirs(root)
    launcher = root / "bin" / "cellflow"
    found = run([launcher, "-c", "import cellflow; print(cellflow.__file__)"], workdir).stdout
    assert pathlib.Path(found.strip()).resolve() == (package / "__init__.py").resolve()
    layer = run([launcher, "--espresso", "-c", "import espressomd; print(espressomd.__file__)"],
                workdir).stdout
    assert pathlib.Path(layer.strip()).resolve().is_relative_to(package.resolve())
    out = workdir / "out"
    result = run([launcher, root / "share" / "cellflow" / "samples" / "shear_flow.py",
                  "--steps", "200", "--no-plot", "--out", out], workdir)
    assert (out / "profile.dat").stat().st_size > 0, result.stdout
    # the sample compares the start-up profile with the analytic series
    assert "max deviation from the analytic profile" in result.stdout


def test_sample_runs_from_the_prefix(prefix, tmp_path):
    check_runs(prefix, tmp_path)


def test_relocated_prefix(prefix, tmp_path):
    moved = tmp_path / "moved"
    shutil.copytree(prefix, moved, symlinks=True)
    work = tmp_path / "work"
    work.mkdir()
    check_runs(moved, work)
