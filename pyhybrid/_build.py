"""cffi build script (out-of-line API mode) for the collision core in ``csrc/``.

Run by setuptools through ``setup.py`` (``cffi_modules``) or directly
(``python pyhybrid/_build.py``) to rebuild the extension in place.  GSL is located with pkg-config;
a missing GSL stops the build with the Debian package to install.
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import sys
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
CSRC = ROOT / "csrc"


def _pkg_config(*args: str) -> list[str]:
    if shutil.which("pkg-config") is None:
        sys.exit("pyhybrid build: pkg-config not found (Debian: apt-get install pkg-config)")
    try:
        out = subprocess.run(
            ["pkg-config", *args, "gsl"], check=True, capture_output=True, text=True
        ).stdout
    except subprocess.CalledProcessError:
        sys.exit("pyhybrid build: GSL not found by pkg-config (Debian: apt-get install libgsl-dev)")
    return out.split()


def _cdef() -> str:
    """The public header without comments and preprocessor lines: the cdef mirrors hyb.h."""
    text = (CSRC / "hyb.h").read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"#ifdef __cplusplus.*?#endif", "", text, flags=re.S)
    consts = [f"#define {m[0]} {m[1]}" for m in re.findall(r"#define (HYB_\w+) (\d+)\b", text)]
    decls = [ln for ln in text.splitlines() if not ln.lstrip().startswith("#")]
    return "\n".join(consts + decls)


def _build_hash(sources: list[Path]) -> str:
    h = hashlib.sha256()
    for p in sorted(sources + [CSRC / "hyb.h", CSRC / "internal.h", CSRC / "vec.h"]):
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


SOURCES = sorted(CSRC.glob("*.c"))
BUILD_HASH = _build_hash(SOURCES)

ffibuilder = FFI()
ffibuilder.cdef(_cdef())
ffibuilder.set_source(
    "pyhybrid._hybcore",
    '#include "hyb.h"',
    sources=[str(p.relative_to(ROOT)) for p in SOURCES],  # relative: objects stay in build/
    include_dirs=[str(CSRC)] + [f[2:] for f in _pkg_config("--cflags-only-I")],
    library_dirs=[f[2:] for f in _pkg_config("--libs-only-L")],
    libraries=[f[2:] for f in _pkg_config("--libs-only-l")],
    # no FMA contraction and no errno from sqrt: the Coulomb loop vectorises and gives the
    # same bits in every instruction-set clone (csrc/coulomb.c).  No trapping math (the core
    # never reads the floating-point exception flags): without it GCC does not turn the
    # selects of the contact laws into blends without AVX-512's masks, and their loop ran
    # scalar in the AVX2 clone (csrc/contact.c); every operation and its order, so every
    # result, stays the same.
    extra_compile_args=[
        "-O3",
        "-std=c11",
        "-fopenmp-simd",
        "-ffp-contract=off",
        "-fno-math-errno",
        "-fno-trapping-math",
        "-Wall",
        "-Wno-unknown-pragmas",
    ],
    define_macros=[("HYB_BUILD_HASH", f'"{BUILD_HASH}"')],
)

if __name__ == "__main__":
    # Rebuild in place (objects under build/, the extension beside this file).  --force:
    # build_ext does not track header dependencies or the build-hash define, and the
    # Makefile calls this only when a source changed anyway.
    cmd = [sys.executable, "setup.py", "-q", "build_ext", "--inplace", "--force"]
    subprocess.run(cmd, cwd=ROOT, check=True)
