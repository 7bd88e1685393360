# Sourced by tools/provision.sh and tools/kokkos_headers_check.sh: files from Debian's archive, through an apt
# configuration of grainstate's own. The machine's apt files are read (for the archive's address and key) and
# never written; the lists and downloads live under $GRAINSTATE_DEPS/apt.
#
#   debian_fetch source|binary PACKAGE VERSION SUITE FILE SHA256 DEST_DIR
#       puts FILE (a file of source package PACKAGE, or the .deb of binary package PACKAGE, at VERSION, from
#       SUITE) into DEST_DIR after checking its SHA-256. Returns 0; 1 with a message on stderr naming what
#       failed (the suite's list, the version no longer listed, the archive's refusal, the checksum).
#
# Environment: GRAINSTATE_DEBIAN_MIRROR (the archive's address, default: the machine's own Debian source),
#              GRAINSTATE_DEPS (cache prefix, default $HOME/.cache/grainstate).

# The machine's Debian archive: the URI of the deb entry whose suites include this release's codename.
debian_mirror() {
  if [ -n "${GRAINSTATE_DEBIAN_MIRROR:-}" ]; then echo "$GRAINSTATE_DEBIAN_MIRROR"; return 0; fi
  local codename f
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    awk -v want="$codename" '
      BEGIN { RS = ""; FS = "\n" }
      {
        types = ""; uris = ""; suites = ""
        for (i = 1; i <= NF; i++) {
          if ($i ~ /^Types:/) types = $i
          if ($i ~ /^URIs:/) { uris = $i; sub(/^URIs:[ \t]*/, "", uris) }
          if ($i ~ /^Suites:/) suites = " " $i " "
        }
        if (types ~ /[ \t]deb([ \t]|$)/ && index(suites, " " want " ") > 0) { split(uris, u, " "); print u[1]; exit }
      }' "$f"
  done | head -n1 | grep . && return 0
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    sed -n -E "s/^deb[ \t]+(\[[^]]*\][ \t]+)?([^ \t]+)[ \t]+$codename[ \t].*/\2/p" "$f"
  done | head -n1 | grep . && return 0
  return 1
}

# The apt options of the private configuration for SUITE (its sources list written anew from the mirror in force);
# prints one option a line.
debian_apt_config() {
  local suite="$1" root mirror key=/usr/share/keyrings/debian-archive-keyring.gpg
  root="${GRAINSTATE_DEPS:-${HOME:-/root}/.cache/grainstate}/apt/$suite"
  mkdir -p "$root/lists/partial" "$root/cache/archives/partial" "$root/parts" "$root/prefs"
  mirror=$(debian_mirror) || { echo "no Debian archive in the machine's apt sources (set GRAINSTATE_DEBIAN_MIRROR)" >&2; return 1; }
  [ -f "$key" ] || { echo "Debian's archive key $key is missing (package debian-archive-keyring)" >&2; return 1; }
  printf 'deb [signed-by=%s] %s %s main\ndeb-src [signed-by=%s] %s %s main\n' \
    "$key" "$mirror" "$suite" "$key" "$mirror" "$suite" > "$root/sources.list"
  printf '%s\n' "-o" "Dir::Etc::SourceList=$root/sources.list" "-o" "Dir::Etc::SourceParts=$root/parts" \
    "-o" "Dir::Etc::PreferencesParts=$root/prefs" "-o" "Dir::State::Lists=$root/lists" \
    "-o" "Dir::Cache=$root/cache" "-o" "APT::Sandbox::User=root"
}

debian_fetch() {
  local kind="$1" pkg="$2" version="$3" suite="$4" file="$5" sha="$6" dest="$7"
  local opts tmp listed fetch
  if [ -f "$dest/$file" ] && echo "$sha  $dest/$file" | sha256sum -c --status; then return 0; fi
  mapfile -t opts < <(debian_apt_config "$suite") || return 1
  [ "${#opts[@]}" -gt 0 ] || return 1
  if ! apt-get "${opts[@]}" update -qq >/dev/null 2>&1; then
    echo "cannot read Debian's $suite package lists (apt-get update with grainstate's configuration failed)" >&2
    return 1
  fi
  if [ "$kind" = source ]; then
    listed=$(apt-get "${opts[@]}" source --print-uris -qq "$pkg=$version" 2>/dev/null | grep -F "'" | grep -F " $file ")
  else
    listed=$(apt-get "${opts[@]}" download --print-uris -qq "$pkg=$version" 2>/dev/null | grep -F " $file ")
  fi
  if [ -z "$listed" ]; then
    echo "Debian's $suite no longer lists $pkg $version ($file)" >&2
    return 1
  fi
  tmp=$(mktemp -d)
  if [ "$kind" = source ]; then fetch=(source --download-only "$pkg=$version"); else fetch=(download "$pkg=$version"); fi
  if ! (cd "$tmp" && apt-get "${opts[@]}" -qq -o Acquire::Retries=2 "${fetch[@]}") > "$tmp/apt.log" 2>&1 ||
     [ ! -f "$tmp/$file" ]; then
    echo "Debian's archive lists $file but did not serve it: $(grep -m1 '^E:' "$tmp/apt.log" | cut -c1-200)" >&2
    rm -rf "$tmp"
    return 1
  fi
  if ! echo "$sha  $tmp/$file" | sha256sum -c --status; then
    echo "$file from Debian's archive does not have the SHA-256 grainstate records ($sha)" >&2
    rm -rf "$tmp"
    return 1
  fi
  mkdir -p "$dest" && mv "$tmp/$file" "$dest/$file"
  rm -rf "$tmp"
}
