#!/usr/bin/env bash
# Set up the bie_mpi development environment (idempotent; safe to re-run).
#
#   bash scripts/setup.sh
#
# Route A ("cluster module"): a python3 on PATH can already
#   `from petsc4py import PETSc` -> that interpreter is used as is.
# Route B (Debian 12): /usr/bin/python3 + Debian's python3-petsc4py-{complex,real}
#   etc., installed with apt-get when missing (root only; otherwise the apt
#   command is printed and we exit 1).
# Then: .venv (--system-site-packages) at the repo root, the project installed
# editable with --no-deps (pip must never fetch numpy 2 / h5py / petsc4py from
# PyPI), test tools, and an mpirun wrapper that lets OpenMPI run as root.
set -euo pipefail

SECONDS=0
START_NS=$(date +%s%N)
finish() {
    local rc=$?
    local end_ns
    end_ns=$(date +%s%N)
    local ms=$(( (end_ns - START_NS) / 1000000 ))
    if [ "$rc" -eq 0 ]; then
        printf '[setup] done in %d.%03d s\n' $((ms / 1000)) $((ms % 1000))
    else
        printf '[setup] FAILED (exit %d) after %d.%03d s\n' "$rc" $((ms / 1000)) $((ms % 1000)) >&2
    fi
}
trap finish EXIT

log()  { echo "[setup] $*"; }
warn() { echo "[setup] WARNING: $*" >&2; }
die()  { echo "[setup] ERROR: $*" >&2; exit 1; }

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV="$ROOT/.venv"
MARKER="bie_mpi-mpirun-wrapper"   # marks files this script owns
IS_ROOT=0; [ "$(id -u)" -eq 0 ] && IS_ROOT=1

# Serialise concurrent runs (e.g. `make -j run test`).
if command -v flock >/dev/null 2>&1; then
    exec 9>"$ROOT/.setup.lock"
    flock 9
fi

# Debian packages wanted on route B; the last three have a PyPI fallback.
DEBIAN_CORE=(python3-petsc4py-complex python3-petsc4py-real python3-mpi4py python3-h5py-mpi
             python3-matplotlib python3-yaml python3-scipy python3-venv
             python3-setuptools python3-wheel)
DEBIAN_TEST=(python3-pytest python3-mpmath python3-hypothesis)
# numba compiles the inner loops of the element rules (bie_mpi/bem/compiled.py): measured 3-5x faster
# assembly than NumPy's temporaries (docs/performance.md, "Assembly speed"). Debian 12's 0.56 matches its
# numpy; the PyPI fallback (numba 0.57/0.58 support numpy 1.24) is held to the installed numpy by the constraints.
DEBIAN_COMPILED=(python3-numba)
# The xarray view of the output files (bie_mpi.results.xarray_view, Result.to_xarray, the file-layout tests):
# optional for the solver, installed by the set-up. Their PyPI fallbacks (pinned to Debian 12's versions)
# need numpy and pandas, kept at the installed versions by the constraints; a failed fallback only warns
# (the xarray tests then skip).
DEBIAN_XARRAY=(python3-xarray python3-h5netcdf)
# SLURM for tests/integration/test_slurm.py (a one-node cluster on localhost, scripts/slurm_localhost.sh); installed
# with the rest when missing (root only); if Debian has none of them the test skips (not fatal here).
DEBIAN_SLURM=(slurm-wlm munge libpmix-dev)
# PyPI fallbacks (pure Python, none of them depends on numpy; numba's wheel does, and is held to it).
declare -A PIP_FALLBACK=(
    [python3-numba]='numba>=0.57,<0.59'
    [python3-pytest]='pytest>=7.2,<9'
    [python3-mpmath]='mpmath>=1.2,<2'
    [python3-hypothesis]='hypothesis>=6.60,<7'
    [python3-wheel]='wheel>=0.38,<0.46'
    [python3-setuptools]='setuptools>=64,<76'
    [python3-xarray]='xarray==2023.1.0'
    [python3-h5netcdf]='h5netcdf==1.1.0'
)
declare -A IMPORT_NAME=([python3-numba]=numba [python3-pytest]=pytest [python3-mpmath]=mpmath
                        [python3-hypothesis]=hypothesis [python3-wheel]=wheel
                        [python3-xarray]=xarray [python3-h5netcdf]=h5netcdf)
is_optional() { printf '%s\n' "${DEBIAN_XARRAY[@]}" | grep -qxF "$1"; }

# --------------------------------------------------------------------------
# 1. Route choice
# --------------------------------------------------------------------------
# Probe python3 on PATH without our own venv (an activated .venv would
# otherwise look like a "cluster module").
probe_path=$(printf '%s' "$PATH" | tr ':' '\n' | grep -vxF "$VENV/bin" | paste -sd: -)
ROUTE=""
PY=""
if cand=$(PATH="$probe_path" command -v python3 2>/dev/null) \
   && cand_exe=$(cd / && PATH="$probe_path" "$cand" -c 'import sys; print(sys.executable)' 2>/dev/null) \
   && (cd / && "$cand_exe" -c 'from petsc4py import PETSc' >/dev/null 2>&1); then
    case "$(readlink -f "$cand_exe")" in
        /usr/bin/python3*) ;;                    # Debian's own python with PETSC_DIR exported: route B
        *) ROUTE=cluster; PY="$cand_exe" ;;
    esac
fi

debian_petsc_dirs() {  # newest Debian build for each scalar type, one per line
    local s d
    for s in complex real; do
        d=$(ls -d /usr/lib/petscdir/petsc3.*/*-linux-gnu-"$s" 2>/dev/null | sort -V | tail -n 1 || true)
        [ -n "$d" ] && echo "$d"
    done
    return 0
}

debian_imports_ok() {  # all core imports work under every Debian PETSC_DIR (complex and real)
    local dirs d n=0
    dirs=$(debian_petsc_dirs)
    for d in $dirs; do
        n=$((n + 1))
        (cd / && PETSC_DIR="$d" /usr/bin/python3 -c \
            'import petsc4py, mpi4py, h5py, yaml, scipy, matplotlib; from petsc4py import PETSc' \
            >/dev/null 2>&1) || return 1
    done
    [ "$n" -eq 2 ]
}

pkg_installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
pkg_available() {
    local c
    c=$(apt-cache policy "$1" 2>/dev/null | awk '/Candidate:/ {print $2}')
    [ -n "$c" ] && [ "$c" != "(none)" ]
}

PIP_EXTRA=()      # PyPI fallbacks to install into the venv
PIP_OPTIONAL=()   # the same for DEBIAN_XARRAY: a failure warns
add_fallback() {  # $1 = Debian package with a PyPI fallback
    local spec=${PIP_FALLBACK[$1]}
    if is_optional "$1"; then
        printf '%s\n' "${PIP_OPTIONAL[@]:-}" | grep -qxF "$spec" || PIP_OPTIONAL+=("$spec")
    else
        printf '%s\n' "${PIP_EXTRA[@]:-}" | grep -qxF "$spec" || PIP_EXTRA+=("$spec")
    fi
}
if [ "$ROUTE" = cluster ]; then
    log "route: cluster module -- $PY already imports petsc4py.PETSc (PETSC_DIR=${PETSC_DIR:-<unset>})"
else
    ROUTE=debian
    PY=/usr/bin/python3
    [ -x "$PY" ] || die "no petsc4py-capable python3 on PATH and no /usr/bin/python3"
    log "route: Debian packages with $PY"
    missing=()
    for p in "${DEBIAN_CORE[@]}" "${DEBIAN_COMPILED[@]}" "${DEBIAN_TEST[@]}" "${DEBIAN_XARRAY[@]}" "${DEBIAN_SLURM[@]}"; do
        pkg_installed "$p" || missing+=("$p")
    done
    core_ok=1; debian_imports_ok || core_ok=0
    if [ "$core_ok" -eq 1 ] && [ ${#missing[@]} -eq 0 ]; then
        log "Debian packages: all present (apt skipped)"
    elif [ "$IS_ROOT" -eq 1 ] && command -v apt-get >/dev/null 2>&1; then
        log "Debian packages missing: ${missing[*]:-<none, but imports fail>}"
        export DEBIAN_FRONTEND=noninteractive
        t0=$SECONDS
        log "+ apt-get update"
        apt-get update -q
        [ ${#missing[@]} -eq 0 ] && missing=("${DEBIAN_CORE[@]}")   # imports broken: reinstall core set
        to_install=()
        for p in "${missing[@]}"; do
            if pkg_available "$p"; then
                to_install+=("$p")
            elif [ -n "${PIP_FALLBACK[$p]:-}" ]; then
                warn "Debian has no package $p: will pip-install '${PIP_FALLBACK[$p]}' into the venv"
                add_fallback "$p"
            elif printf '%s\n' "${DEBIAN_SLURM[@]}" | grep -qxF "$p"; then
                warn "Debian has no package $p: the SLURM test (tests/integration/test_slurm.py) will skip"
            else
                die "Debian has no package $p and there is no safe PyPI fallback for it"
            fi
        done
        if [ ${#to_install[@]} -gt 0 ]; then
            log "+ apt-get install -y ${to_install[*]}"
            apt-get install -y -q "${to_install[@]}"
        fi
        log "apt took $((SECONDS - t0)) s"
        debian_imports_ok || die "Debian packages installed but petsc4py/mpi4py/h5py/yaml/scipy/matplotlib still fail to import under both PETSC_DIRs"
    elif [ "$core_ok" -eq 0 ]; then
        echo "[setup] ERROR: the Debian PETSc stack is missing and we are not root. Ask an admin to run:" >&2
        echo "  sudo apt-get update && sudo apt-get install -y ${DEBIAN_CORE[*]} ${DEBIAN_COMPILED[*]} ${DEBIAN_TEST[*]} ${DEBIAN_XARRAY[*]} ${DEBIAN_SLURM[*]}" >&2
        exit 1
    else
        # Not root, core stack fine, only test/build helpers missing: PyPI fallbacks.
        for p in "${missing[@]}"; do
            if [ -n "${PIP_FALLBACK[$p]:-}" ]; then
                add_fallback "$p"
            else
                warn "Debian package $p is not installed (not root; continuing)"
            fi
        done
    fi
    log "Debian PETSc builds: $(debian_petsc_dirs | paste -sd' ' -)"
fi

# --------------------------------------------------------------------------
# 2. The venv
# --------------------------------------------------------------------------
venv_ok() {
    [ -x "$VENV/bin/python" ] && [ -f "$VENV/pyvenv.cfg" ] || return 1
    grep -Eq '^include-system-site-packages *= *true' "$VENV/pyvenv.cfg" || return 1
    local want have
    want=$(cd / && "$PY" -c 'import sys, os; print(os.path.realpath(sys.executable))')
    have=$(cd / && "$VENV/bin/python" -c 'import sys, os; print(os.path.realpath(getattr(sys, "_base_executable", sys.executable)))' 2>/dev/null) || return 1
    [ "$want" = "$have" ] || return 1
    (cd / && "$VENV/bin/python" -m pip --version >/dev/null 2>&1) || return 1
}
if venv_ok; then
    log "venv: $VENV ok (from $PY)"
else
    [ -e "$VENV" ] && { log "venv: $VENV missing pieces or made from another python: recreating"; rm -rf "$VENV"; }
    log "+ $PY -m venv --system-site-packages $VENV"
    "$PY" -m venv --system-site-packages "$VENV"
fi
VPY="$VENV/bin/python"

# Pin what pip must never replace (numpy 2 breaks Debian's petsc4py and h5py).
CONSTRAINTS="$VENV/bie_mpi-constraints.txt"
(cd / && "$VPY" - <<'PYEOF') > "$CONSTRAINTS"
import importlib.metadata as md
for name in ("numpy", "scipy", "h5py", "mpi4py", "petsc4py", "matplotlib", "PyYAML", "pandas"):
    try:
        print(f"{name}=={md.version(name)}")
    except md.PackageNotFoundError:
        pass
PYEOF
PIP=("$VPY" -m pip --disable-pip-version-check --no-input)

# Build helpers for the editable install (setuptools >= 64 for PEP 660; wheel for setuptools < 70.1).
if ! (cd / && "$VPY" -c 'import setuptools, wheel, sys; sys.exit(int(setuptools.__version__.split(".")[0]) < 64)' 2>/dev/null); then
    log "+ pip install 'setuptools>=64,<76' 'wheel>=0.38' (build helpers missing in venv)"
    "${PIP[@]}" install -q -c "$CONSTRAINTS" 'setuptools>=64,<76' 'wheel>=0.38'
fi

# numba, the test tools and the xarray view: Debian's if visible, else the PyPI fallbacks.
for p in "${DEBIAN_COMPILED[@]}" "${DEBIAN_TEST[@]}" "${DEBIAN_XARRAY[@]}"; do
    mod=${IMPORT_NAME[$p]}
    (cd / && "$VPY" -c "import $mod" 2>/dev/null) || add_fallback "$p"
done
if [ ${#PIP_EXTRA[@]} -gt 0 ]; then
    log "+ pip install -c $CONSTRAINTS ${PIP_EXTRA[*]}"
    "${PIP[@]}" install -q -c "$CONSTRAINTS" "${PIP_EXTRA[@]}"
fi
if [ ${#PIP_OPTIONAL[@]} -gt 0 ]; then
    log "+ pip install -c $CONSTRAINTS ${PIP_OPTIONAL[*]} (optional: the xarray view)"
    "${PIP[@]}" install -q -c "$CONSTRAINTS" "${PIP_OPTIONAL[@]}" \
        || warn "pip could not install ${PIP_OPTIONAL[*]}: Result.to_xarray and the xarray tests are unavailable (they skip)"
fi

# The project itself: editable, no deps, no isolated build env (so no PyPI access).
STAMP="$VENV/.bie_mpi-install.sha256"
want_stamp=$(sha256sum pyproject.toml | cut -d' ' -f1)
installed_here=$(cd / && "$VPY" -c '
import importlib.util, os, sys
s = importlib.util.find_spec("bie_mpi")
print(os.path.dirname(os.path.realpath(s.origin)) if s and s.origin else "")' 2>/dev/null || true)
if [ "$installed_here" = "$ROOT/bie_mpi" ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want_stamp" ]; then
    log "bie_mpi: editable install up to date"
else
    log "+ $VENV/bin/pip install --no-deps --no-build-isolation -e ."
    "${PIP[@]}" install -q --no-deps --no-build-isolation -e "$ROOT"
    echo "$want_stamp" > "$STAMP"
fi

# Guard: nothing above may have swapped numpy for a PyPI build.
np_where=$(cd / && "$VPY" -c 'import numpy, os; print(numpy.__version__, os.path.dirname(numpy.__file__))')
log "numpy in venv: $np_where"
if [ "$ROUTE" = debian ]; then
    case "$np_where" in
        *" /usr/lib/python3/dist-packages/"*) ;;
        *) die "venv numpy is not Debian's ($np_where): remove it with '$VPY -m pip uninstall numpy'" ;;
    esac
fi

# --------------------------------------------------------------------------
# 3. mpirun wrapper (OpenMPI refuses root without two variables)
# --------------------------------------------------------------------------
REAL_MPIRUN=""
if [ "$ROUTE" = debian ] && [ -x /usr/bin/mpirun ]; then
    REAL_MPIRUN=/usr/bin/mpirun
else
    while IFS= read -r m; do
        [ -n "$m" ] || continue
        if ! grep -qs "$MARKER" "$m"; then REAL_MPIRUN=$m; break; fi
    done < <(PATH="$probe_path" type -ap mpirun 2>/dev/null | awk '!seen[$0]++')
fi
[ -n "$REAL_MPIRUN" ] || die "no mpirun found (Debian: apt-get install openmpi-bin)"

wrapper_text() {
    cat <<EOF
#!/bin/sh
# $MARKER: written by bie_mpi's scripts/setup.sh; re-run it to update, delete to remove.
# OpenMPI refuses to run as root without these; oversubscribe lets -n exceed the cores.
export OMPI_ALLOW_RUN_AS_ROOT="\${OMPI_ALLOW_RUN_AS_ROOT:-1}"
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="\${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}"
export OMPI_MCA_rmaps_base_oversubscribe="\${OMPI_MCA_rmaps_base_oversubscribe:-1}"
exec $REAL_MPIRUN "\$@"
EOF
}
install_wrapper() {  # $1 = destination
    local dest=$1 tmp
    if [ -e "$dest" ] && ! grep -qs "$MARKER" "$dest"; then
        warn "$dest exists and is not ours: left alone"
        return 0
    fi
    tmp=$(mktemp)
    wrapper_text > "$tmp"
    if [ -f "$dest" ] && cmp -s "$tmp" "$dest"; then
        rm -f "$tmp"; log "mpirun wrapper $dest: up to date (-> $REAL_MPIRUN)"
    else
        install -m 0755 "$tmp" "$dest"; rm -f "$tmp"
        log "mpirun wrapper $dest: written (-> $REAL_MPIRUN)"
    fi
}
if [ "$IS_ROOT" -eq 1 ]; then
    install_wrapper /usr/local/bin/mpirun
    resolved=$(cd / && env -i HOME="$HOME" TERM=dumb bash -lc 'command -v mpirun' 2>/dev/null || true)
    resolved_cur=$(cd / && bash -lc 'command -v mpirun' 2>/dev/null || true)
    if [ "$resolved" = /usr/local/bin/mpirun ] && [ "$resolved_cur" = /usr/local/bin/mpirun ]; then
        log "fresh 'bash -lc': mpirun -> /usr/local/bin/mpirun"
    else
        warn "in a fresh 'bash -lc' mpirun resolves to '${resolved_cur:-none}' (clean env: '${resolved:-none}'), not /usr/local/bin/mpirun; use $VENV/bin/mpirun"
    fi
fi
install_wrapper "$VENV/bin/mpirun"

# --------------------------------------------------------------------------
# 4. Final checks
# --------------------------------------------------------------------------
log "+ $VPY -c 'import bie_mpi'"
(cd / && "$VPY" -c 'import bie_mpi, sys; print("[setup]   bie_mpi", bie_mpi.__version__, "from", bie_mpi.__file__)')
if xr_where=$(cd / && "$VPY" -c 'import os, xarray, h5netcdf; print("xarray", xarray.__version__, "h5netcdf", h5netcdf.__version__, "from", os.path.dirname(os.path.dirname(xarray.__file__)))' 2>/dev/null); then
    log "xarray view: $xr_where"
else
    warn "xarray / h5netcdf do not import in the venv: Result.to_xarray and the xarray tests are unavailable (optional)"
fi

HELLO=$(mktemp --suffix=.py)
cat > "$HELLO" <<'PYEOF'
import bie_mpi  # picks PETSC_DIR from BIE_MPI_SCALAR before petsc4py loads
from petsc4py import PETSc
c = PETSc.COMM_WORLD
PETSc.Sys.syncPrint(f"[setup]   hello from rank {c.rank}/{c.size}: PETSc {'.'.join(map(str, PETSc.Sys.getVersion()))}, "
                    f"scalar {PETSc.ScalarType.__name__}")
PETSc.Sys.syncFlush()
assert c.size == 2, c.size
PYEOF
MPI_BIN="$VENV/bin/mpirun"; [ "$IS_ROOT" -eq 1 ] && [ -x /usr/local/bin/mpirun ] && grep -qs "$MARKER" /usr/local/bin/mpirun && MPI_BIN=/usr/local/bin/mpirun
scalars=complex
if [ "$ROUTE" = debian ]; then scalars="complex real"; fi
unset_petsc=(); [ "$ROUTE" = debian ] && unset_petsc=(-u PETSC_DIR)   # a cluster module keeps its PETSC_DIR
for s in $scalars; do
    log "+ BIE_MPI_SCALAR=$s $MPI_BIN -n 2 $VPY <hello.py>"
    if ! (cd / && env "${unset_petsc[@]}" BIE_MPI_SCALAR="$s" OPENBLAS_NUM_THREADS=1 \
            timeout -k 10 180 "$MPI_BIN" -n 2 "$VPY" "$HELLO" </dev/null); then
        rm -f "$HELLO"
        die "two-rank PETSc hello ($s) failed"
    fi
done
rm -f "$HELLO"
log "route=$ROUTE python=$PY venv=$VENV mpirun=$MPI_BIN -> $REAL_MPIRUN"
