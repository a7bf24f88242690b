"""Builds kinefit._kinefit with the project's CMake (the same build as scripts/build, in
build/python-pip) and packages it with python/kinefit. Used by `pip install .`."""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = ROOT / "build" / "python-pip"
        env = dict(os.environ, CCACHE_BASEDIR=str(ROOT), CCACHE_NOHASHDIR="1")
        configure = ["cmake", "-S", str(ROOT), "-B", str(build), "-G", "Ninja",
                     # the release preset's flags, so that ccache shares its objects
                     "-DCMAKE_BUILD_TYPE=RelWithDebInfo", "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG",
                     "-DKINEFIT_PYTHON=ON", "-DKINEFIT_BUILD_TESTS=OFF", "-DKINEFIT_BUILD_BENCH=OFF",
                     f"-DPython_EXECUTABLE={sys.executable}"]
        if shutil.which("ccache"):
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        subprocess.run(configure, check=True, env=env)
        jobs = os.environ.get("KINEFIT_JOBS", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build), "--target", "_kinefit", "-j", jobs], check=True, env=env)
        built = next((build / "python" / "kinefit").glob("_kinefit*.so"))
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    packages=["kinefit"],
    package_dir={"": "python"},
    package_data={"kinefit": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension("kinefit._kinefit", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
