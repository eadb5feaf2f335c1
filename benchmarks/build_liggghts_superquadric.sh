#!/usr/bin/env bash
# Build LIGGGHTS-PUBLIC 3.8.0 with its superquadric atom style, for
# `liggghts_side_by_side.sh STEPS superquadric` (Debian's `liggghts` package is built
# without it). Installs PREFIX/bin/lmp_sq (default PREFIX /opt/liggghts-sq).
#
#   bash benchmarks/build_liggghts_superquadric.sh [PREFIX]
#
# The source is Debian's orig tarball of the same release. LIGGGHTS' own `make auto`
# builds it with MPI, -O2, SUPERQUADRIC_ACTIVE_FLAG, VTK off, after five small fixes for
# Debian bookworm's make 4.3, binutils 2.40 and gcc 12 (below), and with the deck's
# contact model (Hertz, tangential history, superquadric surface) in the contact-model
# whitelist, so LIGGGHTS compiles its specialised template instead of the generic one
# it otherwise warns about. About 10 minutes on 2 cores, under nice.
set -euo pipefail
prefix=${1:-/opt/liggghts-sq}
work=${PARDEM_LIGGGHTS_BUILD:-/tmp/liggghts-sq-build}
url=http://deb.debian.org/debian/pool/main/l/liggghts/liggghts_3.8.0+repack1.orig.tar.xz
sha256=c18721d9a870c5170f03b91e4f1ffe13335c66ed1f0ff2c64ebd3be91c37867a
command -v mpicxx >/dev/null || { echo "needs mpicxx: bash scripts/setup (Open MPI)" >&2; exit 2; }
mkdir -p "$work"
cd "$work"
if [ ! -f orig.tar.xz ]; then
  echo "[liggghts] downloading $url"
  python3 -c "import sys, urllib.request; urllib.request.urlretrieve(sys.argv[1], 'orig.tar.xz.part')" "$url"
  mv orig.tar.xz.part orig.tar.xz
fi
echo "$sha256  orig.tar.xz" | sha256sum -c --quiet - || { echo "$work/orig.tar.xz: checksum mismatch" >&2; exit 2; }
rm -rf LIGGGHTS-PUBLIC-3.8.0
tar xJf orig.tar.xz
src=$work/LIGGGHTS-PUBLIC-3.8.0/src
python3 - "$src" <<'PY'
import re, sys
from pathlib import Path

src = Path(sys.argv[1])


def edit(name, old, new):
    path = src / name
    text = path.read_text()
    if text.count(old) != 1:
        sys.exit(f"{path}: expected one {old[:60]!r}, found {text.count(old)}")
    path.write_text(text.replace(old, new))


# 1. make >= 4.3 keeps the backslash of \# inside $(shell ...): every configure probe
#    wrote "\#include ..." (Open MPI was then taken for MPICH and the link failed)
make = src / "MAKE/Makefile.auto"
lines = []
for line in make.read_text().splitlines(keepends=True):
    if "$(shell" in line:
        line = re.sub(r"(['\"\s])\\#", r"\1$(HASH)", line)
    lines.append(line)
    if line.startswith("# Output check with echo"):
        lines.append("HASH := \\#\n")
make.write_text("".join(lines))
# 2. an empty rpath list left a bare "-Wl,", which binutils 2.40 refuses
edit("MAKE/Makefile.auto",
     "EXTRA_RPATH = -Wl,$(shell $(ECHO) $(EXTRA_LIB) | grep -oe '\\-L[^ ]*' | sed 's/-L/-rpath,/g' "
     "| tr '\\n' ',' | sed 's/,$$//')\n",
     "EXTRA_RPATH_LIST := $(shell $(ECHO) $(EXTRA_LIB) | grep -oe '\\-L[^ ]*' | sed 's/-L/-rpath,/g' "
     "| tr '\\n' ',' | sed 's/,$$//')\n"
     "ifneq ($(strip $(EXTRA_RPATH_LIST)),)\n    EXTRA_RPATH = -Wl,$(EXTRA_RPATH_LIST)\n"
     "else\n    EXTRA_RPATH =\nendif\n")
# 3. gcc 12 rejects the cast of a temporary stream
edit("utils.h",
     "return static_cast< std::ostringstream & >(( std::ostringstream() << std::dec << a ) ).str();",
     "std::ostringstream oss; oss << std::dec << a; return oss.str();")
# 4. the one VTK dump without a guard: it cannot build with VTK off
for name in ("dump_mesh_vtk.h", "dump_mesh_vtk.cpp"):
    path = src / name
    path.write_text("#ifdef LAMMPS_VTK\n" + path.read_text() + "\n#endif\n")
# 5. gcc 12 rejects a pointer compared with > 0 (meant: not null)
edit("finish.cpp", "if (neighbor->lists[m]->numneigh > 0) {",
     "if (neighbor->lists[m]->numneigh != NULL) {")
PY
cd "$src"
tail -n +11 MAKE/Makefile.user_default > MAKE/Makefile.user  # as `make auto` does itself
sed -i 's/^USE_VTK = "ON"/USE_VTK = "OFF"/; s/^USE_FPIC = "ON"/USE_FPIC = "OFF"/' MAKE/Makefile.user
grep -q '^USE_SUPERQUADRICS = "ON"' MAKE/Makefile.user \
  || { echo "$src/MAKE/Makefile.user: USE_SUPERQUADRICS is not ON" >&2; exit 1; }
echo 'GRAN_MODEL(HERTZ, TANGENTIAL_HISTORY, COHESION_OFF, ROLLING_OFF, SURFACE_SUPERQUADRIC)' \
  > style_contact_model_user.whitelist
echo "[liggghts] building in $src (log: $work/build.log)"
nice -n 19 make -j"$(nproc)" auto > "$work/build.log" 2>&1 \
  || { tail -n 30 "$work/build.log" >&2; echo "LIGGGHTS build failed: $work/build.log" >&2; exit 1; }
install -D -m 755 lmp_auto "$prefix/bin/lmp_sq"
echo "[liggghts] installed $prefix/bin/lmp_sq"
