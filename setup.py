"""setuptools shell of `pip install .` (pyproject.toml): builds the CMake target lt3d_python
(python/CMakeLists.txt) for the interpreter running pip, and packages python/lt3d with it.

The CMake tree is build-pip/ at the repository root ($LT3D_PIP_BUILD_DIR overrides it), one level
deep like the Makefile's build/, so that ccache (with CCACHE_BASEDIR) reuses build/'s objects.
Extra CMake arguments come from $CMAKE_ARGS (e.g. -DLT3D_WITH_TORCH=ON; off by default, as the
Python package does not use the tracker), the build parallelism from $LT3D_JOBS (default: 2)."""

import os
import pathlib
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    """Builds lt3d._lt3d with CMake instead of setuptools' compiler calls."""

    def build_extension(self, ext):
        build_dir = pathlib.Path(os.environ.get("LT3D_PIP_BUILD_DIR", ROOT / "build-pip")).resolve()
        configure = [
            "cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
            "-DLT3D_WITH_TORCH=OFF", "-DLT3D_BUILD_TESTS=OFF", "-DLT3D_BUILD_BENCH=OFF",
            "-DLT3D_BUILD_PYTHON=ON", f"-DPython_EXECUTABLE={sys.executable}",
        ] + shlex.split(os.environ.get("CMAKE_ARGS", ""))
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "lt3d_python", "-j",
                        os.environ.get("LT3D_JOBS", "2")], check=True)
        built = sorted((build_dir / "python" / "lt3d").glob("_lt3d*.so"))
        if not built:
            raise RuntimeError(f"{build_dir}: the CMake build made no _lt3d extension")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    packages=["lt3d"],
    package_dir={"": "python"},
    package_data={"lt3d": ["*.pyi", "py.typed"]},
    ext_modules=[Extension("lt3d._lt3d", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build-python"}},
    zip_safe=False,
)
