# tools/apt-mirror.sh — the Debian mirror of this machine's apt configuration (sourced by
# tools/setup, not run): tools/setup reads the LAMMPS source package's index from it.
#
#   dm2_debian_mirror [ROOT]   prints the URI of the first Debian archive in ROOT/etc/apt
#                              (default ROOT /): sources.list, then sources.list.d/*.list
#                              (one-line format) and *.sources (deb822), in apt's order; else
#                              DM2_DEBIAN_FALLBACK_MIRROR
#
# A Debian archive is an enabled deb or deb-src entry over http(s) with the component main and
# a suite of Debian's (a codename or stable/testing/unstable/..., optionally -updates,
# -backports or -proposed-updates): not a security archive (debian-security, *-security), not
# another distribution's or vendor's repository (their suites are not Debian's). The URI is
# printed without its trailing slash.

DM2_DEBIAN_FALLBACK_MIRROR=http://deb.debian.org/debian

# the one-line entries of a sources.list file as "TYPE URI SUITE COMPONENTS..." lines
_dm2_apt_oneline() {
  awk '
    { sub(/#.*/, "") }
    $1 != "deb" && $1 != "deb-src" { next }
    {
      line = $0
      # options: [ key=value ... ] after the type
      if (match(line, /\[[^]]*\]/)) line = substr(line, 1, RSTART - 1) " " substr(line, RSTART + RLENGTH)
      n = split(line, f, /[ \t]+/)
      out = ""
      for (i = 1; i <= n; i++) if (f[i] != "") out = out (out == "" ? "" : " ") f[i]
      print out
    }' "$1"
}

# the deb822 stanzas of a .sources file as the same lines (one per type, URI and suite)
_dm2_apt_deb822() {
  awk '
    function flush(   nt, nu, ns, t, u, s, i, j, k, ty, ur, su) {
      if (enabled != "no" && types != "" && uris != "" && suites != "") {
        nt = split(types, ty, /[ \t]+/); nu = split(uris, ur, /[ \t]+/)
        ns = split(suites, su, /[ \t]+/)
        for (i = 1; i <= nt; i++) for (j = 1; j <= nu; j++) for (k = 1; k <= ns; k++)
          if (ty[i] != "" && ur[j] != "" && su[k] != "") print ty[i], ur[j], su[k], comps
      }
      types = uris = suites = comps = field = ""; enabled = "yes"
    }
    BEGIN { enabled = "yes" }
    /^#/ { next }
    /^[ \t]*$/ { flush(); next }
    /^[ \t]/ {                       # a continuation line of the field before
      v = $0; gsub(/^[ \t]+|[ \t]+$/, "", v)
      if (field == "types") types = types " " v
      else if (field == "uris") uris = uris " " v
      else if (field == "suites") suites = suites " " v
      else if (field == "components") comps = comps " " v
      next
    }
    {
      key = tolower($0); sub(/:.*/, "", key)
      v = $0; sub(/^[^:]*:[ \t]*/, "", v); sub(/[ \t]+$/, "", v)
      field = key
      if (key == "types") types = v
      else if (key == "uris") uris = v
      else if (key == "suites") suites = v
      else if (key == "components") comps = v
      else if (key == "enabled") enabled = tolower(v)
    }
    END { flush() }' "$1"
}

dm2_debian_mirror() {
  local root=${1:-} etc f
  etc=$root/etc/apt
  local files=()
  [ -f "$etc/sources.list" ] && files+=("$etc/sources.list")
  for f in "$etc"/sources.list.d/*; do
    case $f in *.list|*.sources) [ -f "$f" ] && files+=("$f") ;; esac
  done
  local found=
  for f in "${files[@]+"${files[@]}"}"; do
    found=$(
      case $f in *.sources) _dm2_apt_deb822 "$f" ;; *) _dm2_apt_oneline "$f" ;; esac |
        awk '
          BEGIN {
            n = split("buzz rex bo hamm slink potato woody sarge etch lenny squeeze wheezy " \
                      "jessie stretch buster bullseye bookworm trixie forky duke sid stable " \
                      "oldstable oldoldstable testing unstable experimental", c, " ")
            for (i = 1; i <= n; i++) debian[c[i]] = 1
          }
          {
            type = $1; uri = $2; suite = $3; main = 0
            for (i = 4; i <= NF; i++) if ($i == "main") main = 1
            if (type != "deb" && type != "deb-src") next
            if (uri !~ /^https?:\/\//) next
            if (uri ~ /security/ || suite ~ /security/) next
            sub(/-(updates|backports|backports-sloppy|proposed-updates)$/, "", suite)
            if (!(suite in debian) || !main) next
            sub(/\/+$/, "", uri)
            print uri
            exit
          }') || true
    [ -n "$found" ] && break
  done
  printf '%s\n' "${found:-$DM2_DEBIAN_FALLBACK_MIRROR}"
}
