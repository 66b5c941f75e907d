"""Builds the extension module dyntraj._dyntraj with CMake (target dyntraj_python) for pip /
setuptools; the pure-Python files come from python/dyntraj. The version is CMake's project()
version. DYNTRAJ_CMAKE_BUILD_DIR reuses an existing configured build tree instead of a fresh one
(the ctest packaging test does); CMAKE_BUILD_PARALLEL_LEVEL sets the build's jobs (default 2)."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent

# pip's metadata and wheel steps (setuptools runs bdist_wheel for dist_info too) need the `wheel`
# package, which --no-build-isolation does not install: say so, rather than setuptools' "invalid
# command 'bdist_wheel'".
if {"bdist_wheel", "dist_info", "editable_wheel"} & set(sys.argv[1:]):
    try:
        import wheel  # noqa: F401
    except ImportError:
        sys.exit(f"setup.py: building dyntraj with pip needs the `wheel` package, which "
                 f"{sys.executable} (Python {sys.version.split()[0]}) does not have. Use Debian's "
                 f"/usr/bin/python3, which has it (python3-wheel), by its full path: "
                 f"/usr/bin/python3 -m venv --system-site-packages .venv; "
                 f".venv/bin/pip install --no-build-isolation . (docs/python.md, Install)")


def project_version():
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(r"project\(dyntraj\s+VERSION\s+([0-9.]+)", text).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.environ.get("DYNTRAJ_CMAKE_BUILD_DIR")
        if build_dir:
            build_dir = Path(build_dir).resolve()
        else:
            build_dir = Path(self.build_temp).resolve() / "cmake"
            build_dir.mkdir(parents=True, exist_ok=True)
            subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build_dir), "-G", "Ninja",
                            "-DCMAKE_BUILD_TYPE=Release", "-DDYNTRAJ_PYTHON=ON",
                            f"-DPython3_EXECUTABLE={sys.executable}",
                            "-DDYNTRAJ_BUILD_TESTS=OFF", "-DDYNTRAJ_BUILD_BENCHMARKS=OFF",
                            "-DDYNTRAJ_BUILD_TOOLS=OFF", "-DDYNTRAJ_BUILD_EXAMPLES=OFF",
                            "-DDYNTRAJ_INSTALL=OFF"], check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2")
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "dyntraj_python",
                        "--parallel", jobs], check=True)
        built = sorted((build_dir / "python" / "dyntraj").glob("_dyntraj*.so"))
        if not built:
            raise RuntimeError(f"no _dyntraj module in {build_dir}/python/dyntraj")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[-1], target)


setup(
    version=project_version(),
    packages=["dyntraj"],
    package_dir={"dyntraj": "python/dyntraj"},
    package_data={"dyntraj": ["*.pyi", "py.typed"]},
    ext_modules=[Extension("dyntraj._dyntraj", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
