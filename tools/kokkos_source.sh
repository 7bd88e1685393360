# Sourced by tools/provision.sh and tools/cuda_compile_check.sh (which define say and as_root):
#   kokkos_source WORK DIR   extracts packages/kokkos of Debian's trilinos source package into WORK/DIR,
#                            fetching the tarball into WORK first if it is not there.
kokkos_source() {
  local work="$1" dest="$1/$2" tarball top f tmp
  local src_list=/etc/apt/sources.list.d/grainstate-deb-src.sources
  mkdir -p "$work"
  if ! ls "$work"/trilinos_*.orig.tar.* >/dev/null 2>&1; then
    if [ -z "$(apt-get source --print-uris -qq trilinos 2>/dev/null)" ]; then
      # Derive deb-src entries from the machine's own deb822 / one-line sources; never edit them.
      tmp=$(mktemp)
      for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        grep -q '^Types:.*\bdeb\b' "$f" || continue
        sed -e 's/^Types:.*/Types: deb-src/' "$f" >> "$tmp"; echo >> "$tmp"
      done
      if [ -f /etc/apt/sources.list ]; then
        grep -E '^deb ' /etc/apt/sources.list | sed -e 's/^deb /deb-src /' > "$tmp.list" || true
      fi
      if [ -s "$tmp" ]; then as_root cp "$tmp" "$src_list"; fi
      if [ -s "$tmp.list" ]; then as_root cp "$tmp.list" "${src_list%.sources}.list"; fi
      rm -f "$tmp" "$tmp.list"
      as_root apt-get update -qq
    fi
    (cd "$work" && apt-get source --download-only -qq trilinos >/dev/null)
  fi
  tarball=$(ls "$work"/trilinos_*.orig.tar.* | head -n1)
  rm -rf "$dest" && mkdir -p "$dest"
  # Extract only packages/kokkos (the tarball has one top-level folder).
  top=$( (tar -tf "$tarball" 2>/dev/null || true) | head -n1 | cut -d/ -f1)
  [ -n "$top" ] || { say "cannot read $tarball"; exit 1; }
  tar -xf "$tarball" -C "$dest" --strip-components=3 "$top/packages/kokkos"
  [ -f "$dest/CMakeLists.txt" ] || { say "no packages/kokkos in $tarball"; exit 1; }
}
