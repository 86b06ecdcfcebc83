"""The golden, reproduction and README tests under other round-off: OpenBLAS kernels and NumPy's
SIMD dispatch lowered to its baseline (``make check-platforms``).

The golden copy's tolerances (tests/golden.py) are measured from the spread of every cell
over these same environments; this runs the tests under each of them, so that a tolerance
set too tight for another machine's round-off fails here, not on a user's machine::

    .venv/bin/python -m tests.platforms              # the tests under every environment
    .venv/bin/python -m tests.platforms --list       # the environments, one a line

Each environment runs in its own process (the variables act when the libraries load), two
at a time on the machine's two cores, with one BLAS thread as the golden copy was made.
On the machines this project runs on OpenBLAS picks Haswell by default; SkylakeX's
kernels need AVX-512, which they lack, so it is not among them.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: OpenBLAS kernels that run on any x86-64 machine of this kind besides its default.
KERNELS = ("Sandybridge", "Nehalem", "Prescott")
#: The tests that hold the reproduced numbers, and the README's examples (printed to
#: their last digit: one that follows the round-off is found here, not on a user's CPU).
TESTS = ("tests/test_golden.py", "tests/test_reproductions.py", "tests/test_readme.py")


def lowered_dispatch() -> str | None:
    """NumPy's dispatched SIMD targets that this CPU has, for ``NPY_DISABLE_CPU_FEATURES``
    (NumPy then runs its baseline kernels); None where there is nothing above the baseline.

    Returns
    -------
    str or None
        Space-separated feature names as this NumPy spells them (``X86_V3`` on NumPy 2.4,
        ``AVX2 FMA3 ...`` on NumPy 2.0).
    """
    from numpy._core import _multiarray_umath as umath

    found = [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]
    return " ".join(found) or None


def environments() -> list[tuple[str, dict[str, str]]]:
    """(label, environment variables) of every round-off environment besides the default.

    Returns
    -------
    list of (str, dict)
        One entry per OpenBLAS kernel and one with NumPy's dispatch lowered.
    """
    envs = [(f"OPENBLAS_CORETYPE={k}", {"OPENBLAS_CORETYPE": k}) for k in KERNELS]
    lowered = lowered_dispatch()
    if lowered:
        envs.append((f"NPY_DISABLE_CPU_FEATURES={lowered}",
                     {"NPY_DISABLE_CPU_FEATURES": lowered}))
    return envs


def child_environment(extra: dict[str, str]) -> dict[str, str]:
    """The process environment with one BLAS thread and ``extra`` set.

    Parameters
    ----------
    extra : dict of str to str
        The variables of one round-off environment.

    Returns
    -------
    dict of str to str
    """
    env = dict(os.environ)
    for key in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES"):
        env.pop(key, None)
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", **extra)
    return env


def _run(label: str, extra: dict[str, str]) -> tuple[str, int, float, str]:
    start = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p",
         "no:randomly", *TESTS],
        cwd=ROOT, env=child_environment(extra), capture_output=True, text=True,
    )
    tail = (proc.stdout + proc.stderr).strip().splitlines()
    return label, proc.returncode, time.monotonic() - start, "\n".join(tail[-25:])


def main(argv: list[str]) -> int:
    envs = environments()
    if "--list" in argv:
        print("\n".join(label for label, _ in envs))
        return 0
    failed = 0
    with ThreadPoolExecutor(max_workers=2) as pool:
        for label, code, seconds, tail in pool.map(lambda e: _run(*e), envs):
            verdict = "passed" if code == 0 else f"FAILED (exit {code})"
            print(f"check-platforms: {label}: {verdict} in {seconds:.0f} s", flush=True)
            if code:
                failed += 1
                print(tail, flush=True)
    print(f"check-platforms: {len(envs) - failed} of {len(envs)} environments passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
