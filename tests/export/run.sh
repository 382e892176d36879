#!/usr/bin/env bash
# Export tests: `shellfrag run --export`, then the reference readers read the files back: VTK's
# own XML PolyData reader (the `vtk` wheel from PyPI) for the .vtp frames, ASE (`ase` from PyPI)
# for the extended XYZ file, and the .pvd is parsed as the XML it is. meshio is not used: it
# reads VTK's UnstructuredGrid (.vtu) only, not PolyData.
#
# Environment: SHELLFRAG_BIN (binary to test; default: build it), SHELLFRAG_EXPORT_VENV (virtual
# environment; default ~/.cache/shellfrag-export-venv, made on first use: about 1 GB, vtk is most
# of it; later runs reuse it).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${SHELLFRAG_EXPORT_VENV:-$HOME/.cache/shellfrag-export-venv}"
# The readers' versions, pinned so that a new release cannot change what the test reads.
VTK_VERSION=9.7.2
ASE_VERSION=3.30.0

if [ -z "${SHELLFRAG_BIN:-}" ]; then
  (cd "$root" && cargo build --release -p shellfrag --quiet)
  SHELLFRAG_BIN="${CARGO_TARGET_DIR:-$root/target}/release/shellfrag"
fi
[ -x "$SHELLFRAG_BIN" ] || { echo "no shellfrag binary at $SHELLFRAG_BIN"; exit 1; }

if ! "$venv/bin/python" -c "
import sys, vtk, ase
sys.exit(vtk.vtkVersion.GetVTKVersion() != '$VTK_VERSION' or ase.__version__ != '$ASE_VERSION')
" 2>/dev/null; then
  echo "installing vtk==$VTK_VERSION ase==$ASE_VERSION into $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check --only-binary=:all: \
    "vtk==$VTK_VERSION" "ase==$ASE_VERSION"
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/shellfrag-export.XXXXXX")"
trap 'rm -rf "$work"' EXIT
SHELLFRAG_BIN="$SHELLFRAG_BIN" WORK="$work" "$venv/bin/python" "$here/test_export.py"
