"""pip install --no-build-isolation .  builds the gmopt Python module from the headers in include/ with Debian's
setuptools and pybind11 (python3-setuptools, python3-pybind11, pybind11-dev), offline."""

import re
from pathlib import Path

from pybind11.setup_helpers import ParallelCompile, Pybind11Extension, build_ext
from setuptools import setup

ParallelCompile("GMOPT_BUILD_JOBS").install()  # the four sources at once (GMOPT_BUILD_JOBS=1 for one)

root = Path(__file__).parent
version = ".".join(
    re.search(r"#define GMOPT_VERSION_%s (\d+)" % part, (root / "include/gmopt/version.hpp").read_text()).group(1)
    for part in ("MAJOR", "MINOR", "PATCH"))

module = Pybind11Extension(
    "gmopt._gmopt",
    sorted(str(p.relative_to(root)) for p in (root / "python/src").glob("*.cpp")),
    include_dirs=[str(root / "include")],
    libraries=["z"],
    cxx_std=17,
    extra_compile_args=["-O2"],
)

setup(
    name="gmopt",
    version=version,
    description="Energy minimisation on discrete pairwise graphical models: TRW-S, QPBO, alpha-expansion, swap, "
    "fusion moves, the subproblem theorem",
    packages=["gmopt"],
    package_dir={"gmopt": "python/gmopt"},
    package_data={"gmopt": ["__init__.pyi", "py.typed"]},
    ext_modules=[module],
    cmdclass={"build_ext": build_ext},
    install_requires=["numpy"],
    python_requires=">=3.9",
    zip_safe=False,
)
