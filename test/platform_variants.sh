#!/usr/bin/env bash
# The non-graph suite under other BLAS kernels and other numpy SIMD kernels: what another x86-64 machine
# would run. Every variant must pass: a tolerance that holds on one machine only is a bug.
#
#   test/platform_variants.sh                 # every variant, the whole non-graph suite
#   test/platform_variants.sh test/planner    # arguments go to pytest (files, -k, ...)
#   VARIANTS="Sandybridge numpy-baseline" test/platform_variants.sh
#
# Variants: OPENBLAS_CORETYPE (numpy's and scipy's OpenBLAS, built with DYNAMIC_ARCH) for Haswell, Zen,
# SkylakeX, Sandybridge, Nehalem and Prescott, and NPY_DISABLE_CPU_FEATURES dropping numpy's AVX-512
# kernels, then its AVX2/FMA3 ones too (the names numpy's build dispatches: X86_V3/X86_V4 from numpy 2.4,
# AVX2/FMA3/AVX512F... before). A core type this CPU cannot run (SkylakeX without AVX-512 dies of SIGILL)
# and one that OpenBLAS maps onto kernels an earlier variant already ran (Zen runs Haswell's) are reported
# and not run again; so is a numpy variant that disables nothing this CPU has.
set -u
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
VARIANTS=${VARIANTS:-"default Haswell Zen SkylakeX Sandybridge Nehalem Prescott numpy-no-avx512 numpy-baseline"}
PYTEST_ARGS=("$@")
[ ${#PYTEST_ARGS[@]} -eq 0 ] && PYTEST_ARGS=(test)

# numpy's dispatch targets a variant disables, only if this CPU has one of them (empty: nothing to drop)
NPY_FEATURES='
import re, sys
from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
pattern = {"numpy-no-avx512": r"AVX512|X86_V4", "numpy-baseline": r"AVX512|X86_V4|X86_V3|AVX2|FMA3"}[sys.argv[1]]
names = [n for n in __cpu_dispatch__ if re.search(pattern, n)]
print(" ".join(names) if any(__cpu_features__.get(n) for n in names) else "")
'

# the kernels OpenBLAS runs (numpy's and scipy's copies), after a small computation that must not crash
BLAS_CORES='
import ctypes, glob, os
import numpy as np
import scipy.linalg
a = np.random.default_rng(0).random((64, 64))
np.linalg.eigvals(a @ a); scipy.linalg.expm(a / 64); np.linalg.lstsq(a, a[:, 0], rcond=None)
site = os.path.dirname(os.path.dirname(np.__file__))
names = []
for lib in sorted(glob.glob(os.path.join(site, "numpy.libs", "*openblas*")) + glob.glob(os.path.join(site, "scipy.libs", "*openblas*"))):
    handle = ctypes.CDLL(lib)
    for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                   "openblas_get_corename"):
        get = getattr(handle, symbol, None)
        if get is not None:
            get.restype = ctypes.c_char_p
            names.append(get().decode())
            break
print("/".join(names) or "unknown")
'

declare -A seen
rows=()
failed=0
for variant in $VARIANTS; do
    env=()
    case $variant in
        default) ;;
        numpy-*)
            features=$("$PY" -c "$NPY_FEATURES" "$variant")
            if [ -z "$features" ]; then
                rows+=("$variant|not run: this CPU has none of the kernels it drops|-"); continue
            fi
            env=(NPY_DISABLE_CPU_FEATURES="$features") ;;
        *) env=(OPENBLAS_CORETYPE="$variant") ;;
    esac
    if ! cores=$(env "${env[@]}" "$PY" -c "$BLAS_CORES" 2>/dev/null); then
        rows+=("$variant|not run: this CPU cannot run these kernels|-"); continue
    fi
    key="$cores ${env[*]:-}"
    [ "${variant#numpy-}" = "$variant" ] && key="$cores"
    if [ -n "${seen[$key]:-}" ]; then
        rows+=("$variant|not run: OpenBLAS runs $cores, as for ${seen[$key]}|-"); continue
    fi
    seen[$key]=$variant
    label="$variant (${env[*]:-no override}; OpenBLAS $cores)"
    echo "=== $label"
    start=$(date +%s)
    env "${env[@]}" "$PY" -m pytest -m "not graph" -x -q -p no:cacheprovider "${PYTEST_ARGS[@]}"
    rc=$?
    elapsed=$(( $(date +%s) - start ))
    if [ $rc -eq 0 ]; then result=passed; else result="FAILED (pytest exit $rc)"; failed=1; fi
    rows+=("$label|$result|${elapsed} s")
done

echo
echo "| variant | result | time |"
echo "| --- | --- | --- |"
for row in "${rows[@]}"; do
    IFS='|' read -r name result took <<<"$row"
    echo "| $name | $result | $took |"
done
exit $failed
