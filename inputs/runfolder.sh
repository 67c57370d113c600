#!/bin/sh
# runfolder.sh — the run folder of a deck (impact.in): its guard, its checkpoints, its resume.
# Called by the decks through LAMMPS' shell command (on rank 0); POSIX sh, awk and gzip, and
# python3 for a binary dump (dump.bin: its frames are found by ../tools/dm2tools/lammpsbin.py).
#
#   sh runfolder.sh guard OUT RESUME OVERWRITE   decide how a run may use OUT: writes the word
#                                                fresh, resume or error to OUT/.runfolder and
#                                                the reason of an error to OUT/.runfolder.msg
#   sh runfolder.sh clean OUT                    remove the outputs of a run from OUT
#   sh runfolder.sh resume OUT                   choose the last checkpoint the outputs reach,
#                                                cut every output back to its step, write
#                                                OUT/resume.vars (LAMMPS variables) for the deck
#   sh runfolder.sh compare OUT                  OUT/run.json and OUT/run.json.resume (the
#                                                parameters of the resumed deck) must agree
#   sh runfolder.sh finish OUT                   join the segments of a resumed run's outputs
#   sh runfolder.sh cleanup OUT                  remove the checkpoints (after complete.json)
#
# A run folder holds a complete run when OUT/complete.json exists (the deck writes it last,
# atomically), an incomplete one when OUT/run.json exists without it. Checkpoints are restart
# files OUT/checkpoint.STEP.restart written during the run. A resumed run writes its outputs to
# segments OUT/NAME.part.EXT (LAMMPS cannot append to a compressed dump, and a fix writes its
# header and its first rows anew) and joins the frames and rows after the main file's last step
# to OUT/NAME.EXT at its end (concatenated gzip members are one gzip stream).
set -u

cmd=${1:-}
out=${2:-}
[ -n "$cmd" ] && [ -n "$out" ] || { echo "usage: runfolder.sh guard|clean|resume|compare|finish|cleanup OUT" >&2; exit 2; }

verdict() {  # word [message]
  printf '%s\n' "$1" > "$out/.runfolder"
  printf '%s\n' "${2:-none}" > "$out/.runfolder.msg"
  [ -n "${2:-}" ] && echo "runfolder: $2" >&2
  exit 0
}

# the steps of the checkpoints in OUT, largest first
checkpoints() {
  for f in "$out"/checkpoint.*.restart; do
    [ -f "$f" ] || continue
    s=${f##*/checkpoint.}
    s=${s%.restart}
    case $s in *[!0-9]*|'') continue ;; esac
    echo "$s"
  done | sort -rn
}

BIG=9223372036854775807

# the whole frames of a LAMMPS dump (custom or local) on stdin with $1 < step <= $2 to stdout;
# a frame is whole when its NUMBER OF ATOMS/ENTRIES rows all follow its ITEM: ATOMS/ENTRIES line
frames_in() {
  awk -v lo="$1" -v hi="$2" '
    function flush() { if (have && nrow == nexp && step > lo && step <= hi) printf "%s", buf; have = 0 }
    /^ITEM: TIMESTEP/ { flush(); have = 1; buf = $0 "\n"; state = "step"; nrow = 0; nexp = -1; next }
    !have { next }
    { buf = buf $0 "\n" }
    state == "step" { step = $1 + 0; state = "head"; next }
    /^ITEM: NUMBER OF/ { state = "count"; next }
    state == "count" { nexp = $1 + 0; state = "head"; next }
    /^ITEM: (ATOMS|ENTRIES)/ { state = "rows"; next }
    state == "rows" { nrow++ }
    END { flush() }'
}

# the steps of the whole frames of a dump on stdin
frame_steps() {
  frames_in -1 $BIG | awk '/^ITEM: TIMESTEP/ { getline; print $1 + 0 }'
}

# the whole blocks of a fix ave/chunk file on stdin with $1 < step <= $2; comment lines are
# kept when $3 is 1
chunks_in() {
  awk -v lo="$1" -v hi="$2" -v comments="${3:-1}" '
    /^#/ { if (comments) print; next }
    n == 0 { if (NF < 2) next; step = $1 + 0; n = $2 + 0; buf = $0 "\n"
             if (n == 0 && step > lo && step <= hi) printf "%s", buf; next }
    { buf = buf $0 "\n"; n--; if (n == 0 && step > lo && step <= hi) printf "%s", buf }'
}

# the last step of the whole blocks of a fix ave/chunk file on stdin (-1: none)
chunks_last() {
  chunks_in -1 $BIG 0 | awk 'BEGIN { n = 0; s = -1 }
    n == 0 { n = $2 + 0; t = $1 + 0; if (n == 0) s = t; next } { n--; if (n == 0) s = t } END { print s }'
}

# the rows of a fix print file on stdin with $1 < step <= $2 (first field); comments kept if $3
rows_in() {
  awk -v lo="$1" -v hi="$2" -v comments="${3:-1}" '
    /^#/ { if (comments) print; next } NF > 0 && $1 + 0 > lo && $1 + 0 <= hi { print }'
}

rows_last() {
  awk 'BEGIN { s = -1 } /^#/ { next } NF > 0 { s = $1 + 0 } END { print s }'
}

# the binary dumps' frame reader (standard-library python): beside this script or in the
# project's tools
lammpsbin() {
  here=$(dirname "$0")
  for f in "$here/lammpsbin.py" "$here/../tools/dm2tools/lammpsbin.py"; do
    [ -f "$f" ] && { python3 "$f" "$@"; return; }
  done
  echo "runfolder: lammpsbin.py not found beside $0 or in $here/../tools/dm2tools (needed for a binary dump)" >&2
  return 1
}

# the run's dump: binary (dump.bin) or gzipped text (dump.lammpstrj.gz), and its segment
dump_of() {
  if [ -f "$out/dump.bin" ] || [ -f "$out/dump.part.bin" ]; then
    dump="$out/dump.bin"; part="$out/dump.part.bin"
  else
    dump="$out/dump.lammpstrj.gz"; part="$out/dump.part.lammpstrj.gz"
  fi
}

# the steps of the whole frames of the dump file $1
dump_steps() {
  case $1 in
    *.bin) lammpsbin steps "$1" ;;
    *) gzip -dc "$1" 2>/dev/null | frame_steps ;;
  esac
}

# the whole frames of the dump file $1 with $2 < step <= $3, to stdout (binary, or gzipped)
dump_cut() {
  case $1 in
    *.bin) lammpsbin cut "$1" "$2" "$3" ;;
    *) gzip -dc "$1" 2>/dev/null | frames_in "$2" "$3" | gzip -1 ;;
  esac
}

# append the segment a resumed run wrote (OUT/NAME.part.EXT) to OUT/NAME.EXT: the frames, blocks
# or rows after the last step of the main file
join_parts() {
  dump_of
  if [ -f "$part" ]; then
    last=$(dump_steps "$dump" | tail -1)
    dump_cut "$part" "${last:--1}" $BIG > "$dump.seg" &&
      cat "$dump" "$dump.seg" > "$dump.tmp" && mv "$dump.tmp" "$dump" &&
      rm -f "$dump.seg" "$part" || return 1
  fi
  if [ -f "$out/breaks.part.dump" ]; then
    last=$(frame_steps < "$out/breaks.dump" | tail -1)
    frames_in "${last:--1}" $BIG < "$out/breaks.part.dump" >> "$out/breaks.dump" &&
      rm -f "$out/breaks.part.dump" || return 1
  fi
  if [ -f "$out/fs_grains.part.txt" ]; then
    last=$(chunks_last < "$out/fs_grains.txt")
    chunks_in "$last" $BIG 0 < "$out/fs_grains.part.txt" >> "$out/fs_grains.txt" &&
      rm -f "$out/fs_grains.part.txt" || return 1
  fi
  if [ -f "$out/energy.part.txt" ]; then
    last=$(rows_last < "$out/energy.txt")
    rows_in "$last" $BIG 0 < "$out/energy.part.txt" >> "$out/energy.txt" &&
      rm -f "$out/energy.part.txt" || return 1
  fi
  return 0
}

case $cmd in
guard)
  resume=${3:-no}
  overwrite=${4:-no}
  mkdir -p "$out" || { echo "runfolder: cannot make $out" >&2; exit 1; }
  if [ "$resume" = yes ] && [ "$overwrite" = yes ]; then
    verdict error "resume yes and overwrite yes exclude each other"
  fi
  if [ -f "$out/complete.json" ]; then
    [ "$overwrite" = yes ] && verdict fresh
    [ "$resume" = yes ] && verdict error "$out holds a complete run: nothing to resume (-var overwrite yes runs it again)"
    verdict error "$out holds a complete run: -var overwrite yes replaces it, or choose another -var out"
  fi
  if [ -f "$out/run.json" ]; then
    [ "$overwrite" = yes ] && verdict fresh
    if [ "$resume" = yes ]; then
      [ -n "$(checkpoints)" ] || verdict error "$out holds an incomplete run without a checkpoint: it cannot be resumed (-var overwrite yes runs it again)"
      verdict resume
    fi
    if [ -n "$(checkpoints)" ]; then
      verdict error "$out holds an incomplete run: -var resume yes continues it from its last checkpoint, -var overwrite yes starts it again"
    fi
    verdict error "$out holds an incomplete run without a checkpoint: -var overwrite yes starts it again"
  fi
  [ "$resume" = yes ] && verdict error "$out holds no run to resume (no run.json)"
  verdict fresh
  ;;

clean)
  cd "$out" || exit 1
  rm -f log.lammps dump.bin dump.part.bin dump.lammpstrj.gz dump.part.lammpstrj.gz breaks.dump breaks.part.dump \
    fs_grains.txt fs_grains.part.txt energy.txt energy.part.txt run.json run.json.resume run.vars resume.vars complete.json complete.json.tmp \
    .resumes checkpoints.txt checkpoint.*.restart
  ;;

resume)
  dump_of
  [ -f "$dump" ] || verdict error "$out has no dump (dump.bin or dump.lammpstrj.gz) to continue"
  # the segments of an earlier resume join the outputs first (cut to whole frames below)
  join_parts || verdict error "cannot join the segments of the earlier resume of $out"
  every=$(awk -F'[:,]' '{ for (i = 1; i < NF; i++) if ($i ~ /"dump_every"/) { print $(i + 1) + 0; exit } }' "$out/run.json")
  [ -n "$every" ] && [ "$every" -gt 0 ] 2>/dev/null || verdict error "$out/run.json has no dump_every"
  steps=$(dump_steps "$dump")
  for s in $(checkpoints); do
    # every frame 0, every, ..., up to s must be whole in the dump, the series must reach s
    n=$((s / every + 1))
    have=$(printf '%s\n' "$steps" | awk -v s="$s" -v e="$every" \
      '$1 <= s && $1 % e == 0 && !seen[$1]++ { k++ } END { print k + 0 }')
    [ "$have" -eq "$n" ] || continue
    # a checkpoint is whole once the deck has listed it in checkpoints.txt, which it does in
    # the step after the one that wrote it (a kill -9 may tear the newest)
    grep -qx "$s" "$out/checkpoints.txt" 2>/dev/null || continue
    [ "$(rows_last < "$out/energy.txt")" -ge "$s" ] 2>/dev/null || continue
    [ "$(chunks_last < "$out/fs_grains.txt")" -ge "$s" ] 2>/dev/null || continue
    [ "$(frame_steps < "$out/breaks.dump" | tail -1)" -ge "$s" ] 2>/dev/null || continue
    step=$s
    break
  done
  [ -n "${step:-}" ] || verdict error "no checkpoint of $out is reached by its outputs (dump, energy.txt, fs_grains.txt, breaks.dump): it cannot be resumed"
  dump_cut "$dump" -1 "$step" > "$dump.tmp" && mv "$dump.tmp" "$dump" &&
    frames_in -1 "$step" < "$out/breaks.dump" > "$out/breaks.dump.tmp" && mv "$out/breaks.dump.tmp" "$out/breaks.dump" &&
    chunks_in -1 "$step" < "$out/fs_grains.txt" > "$out/fs_grains.txt.tmp" && mv "$out/fs_grains.txt.tmp" "$out/fs_grains.txt" &&
    rows_in -1 "$step" < "$out/energy.txt" > "$out/energy.txt.tmp" && mv "$out/energy.txt.tmp" "$out/energy.txt" ||
    verdict error "cannot cut the outputs of $out back to step $step"
  # checkpoints beyond the one resumed from belong to outputs that were cut away
  for s in $(checkpoints); do [ "$s" -gt "$step" ] && rm -f "$out/checkpoint.$s.restart"; done
  # the number of this resume (the deck records it in .resumes once the resume is under way)
  count=$(( $(cat "$out/.resumes" 2>/dev/null || echo 0) + 1 ))
  {
    echo "variable rsm_step equal $step"
    echo "variable rsm_file string $out/checkpoint.$step.restart"
    echo "variable rsm_count equal $count"
  } > "$out/resume.vars"
  echo "runfolder: resuming $out from its checkpoint at step $step (resume $count)"
  verdict resume
  ;;

compare)
  if cmp -s "$out/run.json" "$out/run.json.resume"; then
    rm -f "$out/run.json.resume"
    verdict same
  fi
  verdict error "the parameters of this deck differ from those of the run in $out (run.json and run.json.resume): resume with the -var values it was started with"
  ;;

finish)
  join_parts || verdict error "cannot join the segments of the resumed run in $out: the run is not marked complete; -var resume yes tries again"
  verdict finished
  ;;

cleanup)
  rm -f "$out"/checkpoint.*.restart "$out/resume.vars" "$out/checkpoints.txt"
  ;;

*)
  echo "runfolder.sh: unknown command $cmd" >&2
  exit 2
  ;;
esac
