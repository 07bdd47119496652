"""Builds the mocapdb Python package: setuptools drives the repository's CMake build.

The extension module mocapdb._mocapdb is the CMake target mocapdb_python (python/CMakeLists.txt),
built in Release into MOCAPDB_BUILD_DIR (default: <repository>/build-python) with MOCAPDB_JOBS
parallel jobs (default 2), then copied into the package, with the helper program
mocapdb-scene-parse (target of the same name) beside it: the module starts it to parse FBX, glTF
and Collada in a child process, and looks for it there first (importers/isolated_parse.h). Only Debian's packages are needed
(python3-setuptools, python3-numpy, pybind11-dev): install with

    pip install --no-build-isolation --no-index ./python

into a venv made with `python3 -m venv --system-site-packages` (scripts/install_python.sh).
"""

import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent.parent


class CMakeBuild(build_ext):
    """Configures (once) and builds the mocapdb_python target, then copies the module."""

    def build_extension(self, ext):
        build_dir = pathlib.Path(os.environ.get("MOCAPDB_BUILD_DIR") or ROOT / "build-python")
        jobs = os.environ.get("MOCAPDB_JOBS", "2")
        env = dict(os.environ)
        env.setdefault("CCACHE_BASEDIR", str(ROOT))
        env.setdefault("CCACHE_NOHASHDIR", "1")
        if not (build_dir / "CMakeCache.txt").exists():
            subprocess.run(
                ["cmake", "-S", str(ROOT), "-B", str(build_dir),
                 "-DCMAKE_BUILD_TYPE=Release", "-DMOCAPDB_BUILD_PYTHON=ON",
                 "-DMOCAPDB_BUILD_TESTS=OFF", "-DMOCAPDB_BUILD_BENCH=OFF",
                 "-DMOCAPDB_BUILD_WEB=OFF", f"-DPython_EXECUTABLE={sys.executable}"],
                check=True, env=env)
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "mocapdb_python",
                        "mocapdb-scene-parse", "-j", jobs], check=True, env=env)
        built = sorted((build_dir / "python").glob("_mocapdb*.so"))
        if not built:
            raise RuntimeError(f"{build_dir}/python: no _mocapdb*.so after the build")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[-1], target)
        # The helper program that parses FBX, glTF and Collada in a child process
        # (importers/isolated_parse.h) goes beside the module, where the module looks first.
        helper = build_dir / "cli" / "mocapdb-scene-parse"
        if not helper.exists():
            raise RuntimeError(f"{helper}: missing after the build")
        shutil.copyfile(helper, target.parent / helper.name)
        os.chmod(target.parent / helper.name, 0o755)


setup(
    name="mocapdb",
    version="0.1.0",
    description="Motion capture archive and similarity search (A-LTK, DTW, AMSS) over mocapdb's C++ engine",
    packages=["mocapdb"],
    package_data={"mocapdb": ["py.typed", "*.pyi"]},
    ext_modules=[Extension("mocapdb._mocapdb", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    zip_safe=False,
)
