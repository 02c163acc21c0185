# A private apt configuration in a folder of its own: its own sources, lists, cache and an
# empty dpkg status, so apt resolves and downloads packages for a side folder or a sysroot
# without reading or touching the system's. Signatures are checked against Debian's
# keyring. Sourced by scripts/side-packages and scripts/sysroot.
#
# private_apt DIR ARCH SOURCE_LINE...   writes DIR/apt.conf and exports APT_CONFIG to it
private_apt() {
  local dir=$1 arch=$2
  shift 2
  mkdir -p "$dir/etc/sources.list.d" "$dir/etc/apt.conf.d" "$dir/etc/preferences.d" \
    "$dir/lists/partial" "$dir/cache/archives/partial"
  : >"$dir/status"
  printf '%s\n' "$@" >"$dir/etc/sources.list"
  cat >"$dir/apt.conf" <<CONF
Dir::State "$dir";
Dir::State::Lists "$dir/lists";
Dir::State::status "$dir/status";
Dir::Cache "$dir/cache";
Dir::Etc "$dir/etc";
Dir::Etc::SourceList "$dir/etc/sources.list";
Dir::Etc::SourceParts "$dir/etc/sources.list.d";
Dir::Etc::Preferences "$dir/etc/preferences";
Dir::Etc::PreferencesParts "$dir/etc/preferences.d";
APT::Architecture "$arch";
APT::Architectures { "$arch"; };
// Signatures are checked; the Release file's Valid-Until is not: a mirror or snapshot
// of the archive may serve a testing suite's index after its week of validity.
Acquire::Check-Valid-Until "false";
// As root, apt's download user cannot write into the folder: download as root.
APT::Sandbox::User "root";
CONF
  export APT_CONFIG="$dir/apt.conf"
}

# The Debian archive and its keyring, for source lines.
DEBIAN_MIRROR=http://deb.debian.org/debian
DEBIAN_SECURITY_MIRROR=http://deb.debian.org/debian-security
DEBIAN_KEYRING=/usr/share/keyrings/debian-archive-keyring.gpg

# unpack_deb DEB ROOT: unpacks a package's files, keeping ROOT's directory symlinks (the
# merged /usr of a sysroot: lib -> usr/lib), as dpkg does.
unpack_deb() {
  dpkg-deb --fsys-tarfile "$1" | tar -x --keep-directory-symlink -C "$2"
}
