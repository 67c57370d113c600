"""LAMMPS binary custom dumps (``dump custom`` to a file ending in ``.bin``): the frames' layout.

Standard library only: ``inputs/runfolder.sh`` runs this file as a script (with any python3)
to cut and join a resumed run's dump, and :mod:`dm2tools.rundir` reads the frames' numbers
through it (numpy, at the offsets found here).

A frame, as LAMMPS (revision 2 of the format, since 2022) writes it, native byte order:

- int64 ``-len(magic)``, the magic string ``DUMPCUSTOM``, int32 endian flag (1), int32 revision
- int64 step, int64 number of atoms, int32 triclinic flag, 6 x int32 boundary flags
- the box: xlo xhi ylo yhi zlo zhi (float64), then xy xz yz for a triclinic box
- int32 number of columns; int32 length + the unit style (length 0 but in the first frame
  with ``dump_modify units yes``); a byte time flag + float64 time; int32 length + the column
  names (``dump_modify colname`` applied); int32 number of chunks
- each chunk: int32 count of values, then that many float64 (atoms x columns, row by row)

Usage as a script::

    python3 lammpsbin.py steps FILE          the steps of the whole frames, one per line
    python3 lammpsbin.py cut FILE LO HI      the whole frames with LO < step <= HI to stdout
"""

import os
import struct
import sys

MAGIC = b"DUMPCUSTOM"
_I32 = struct.Struct("=i")
_I64 = struct.Struct("=q")


class BinaryDumpError(ValueError):
    """The file is not a LAMMPS binary custom dump of the supported kind."""


class FrameInfo:
    """One frame: ``step``, ``natoms``, ``bounds`` ((lo, hi) x 3), ``columns`` (names),
    ``time`` (or None), ``offset`` and ``end`` (bytes of the file), ``chunks`` ((offset of the
    first value, number of values) each), ``whole`` (all its values are in the file)."""

    __slots__ = ("step", "natoms", "bounds", "columns", "time", "offset", "end", "chunks",
                 "whole", "triclinic")

    @property
    def ncol(self):
        return len(self.columns)


def _read(f, n, path):
    data = f.read(n)
    if len(data) != n:
        raise EOFError
    return data


def read_header(f, path="<dump>", size=None):
    """The :class:`FrameInfo` of the frame at the file position (its chunks located, not
    read; ``whole`` False when the file ends inside it). None at the end of the file;
    :class:`BinaryDumpError` when the bytes there are not a frame; EOFError inside a header.
    ``size``: the file's size in bytes, when the caller knows it (else found here, once)."""
    offset = f.tell()
    if size is None:
        size = os.fstat(f.fileno()).st_size
    first = f.read(8)
    if not first:
        return None
    if len(first) != 8:
        raise EOFError
    (marker,) = _I64.unpack(first)
    if marker != -len(MAGIC):
        raise BinaryDumpError(
            f"{path}: the bytes at offset {offset} are not a frame of a LAMMPS binary custom "
            "dump (revision 2, 'DUMPCUSTOM'); older binary dumps are not read: convert them "
            "with LAMMPS' tools/binary2txt")
    if _read(f, len(MAGIC), path) != MAGIC:
        raise BinaryDumpError(f"{path}: offset {offset}: not a 'DUMPCUSTOM' frame")
    endian, revision = struct.unpack("=ii", _read(f, 8, path))
    if endian != 1:
        raise BinaryDumpError(f"{path}: written with the other byte order (endian flag "
                              f"{endian:#x}); convert it on the machine that wrote it")
    if revision != 2:
        raise BinaryDumpError(f"{path}: binary dump revision {revision}, only 2 is read")
    info = FrameInfo()
    info.offset = offset
    info.step, info.natoms = struct.unpack("=qq", _read(f, 16, path))
    (info.triclinic,) = _I32.unpack(_read(f, 4, path))
    _read(f, 24, path)                                       # the boundary flags
    box = struct.unpack("=6d", _read(f, 48, path))
    info.bounds = ((box[0], box[1]), (box[2], box[3]), (box[4], box[5]))
    if info.triclinic:
        _read(f, 24, path)                                   # xy xz yz
    (nfield,) = _I32.unpack(_read(f, 4, path))
    (nunit,) = _I32.unpack(_read(f, 4, path))
    _read(f, nunit, path)
    info.time = None
    if _read(f, 1, path) != b"\0":
        (info.time,) = struct.unpack("=d", _read(f, 8, path))
    (ncolumns,) = _I32.unpack(_read(f, 4, path))
    info.columns = _read(f, ncolumns, path).decode(errors="replace").split()
    if len(info.columns) != nfield:
        raise BinaryDumpError(f"{path}: the frame of step {info.step} names "
                              f"{len(info.columns)} columns for {nfield} values per atom")
    (nchunk,) = _I32.unpack(_read(f, 4, path))
    info.chunks = []
    info.whole = True
    total = 0
    for _ in range(nchunk):
        head = f.read(4)
        if len(head) != 4:
            info.whole = False
            break
        (count,) = _I32.unpack(head)
        start = f.tell()
        if count < 0 or start + 8 * count > size:
            info.whole = False
            f.seek(size)
            break
        f.seek(start + 8 * count)
        info.chunks.append((start, count))
        total += count
    if info.whole and total != info.natoms * nfield:
        raise BinaryDumpError(f"{path}: the frame of step {info.step} holds {total} values, "
                              f"not {info.natoms} atoms x {nfield} columns")
    info.end = f.tell()
    return info


def is_binary_dump(path):
    """True when the file starts as a LAMMPS binary custom dump (by its bytes, not its name)."""
    try:
        with open(path, "rb") as f:
            head = f.read(8 + len(MAGIC))
    except OSError:
        return False
    return len(head) == 8 + len(MAGIC) and head[8:] == MAGIC and \
        _I64.unpack(head[:8])[0] == -len(MAGIC)


def frames(path):
    """The frames of a binary dump in file order (:class:`FrameInfo`); the last one may be
    cut short (``whole`` False, then nothing follows). A header cut short ends the list."""
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        while True:
            try:
                info = read_header(f, path, size)
            except EOFError:
                return
            if info is None:
                return
            yield info
            if not info.whole:
                return


def whole_frames(path):
    return [fr for fr in frames(path) if fr.whole]


def copy_frames(path, lo, hi, out):
    """Write the whole frames with lo < step <= hi to the binary stream ``out``."""
    with open(path, "rb") as f:
        for fr in whole_frames(path):
            if lo < fr.step <= hi:
                f.seek(fr.offset)
                out.write(f.read(fr.end - fr.offset))


def main(argv):
    if len(argv) >= 2 and argv[0] == "steps":
        for fr in whole_frames(argv[1]):
            print(fr.step)
        return 0
    if len(argv) == 4 and argv[0] == "cut":
        copy_frames(argv[1], int(argv[2]), int(argv[3]), sys.stdout.buffer)
        return 0
    print(__doc__.split("Usage as a script::")[1], file=sys.stderr)
    return 2


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (OSError, BinaryDumpError) as err:
        print(f"lammpsbin.py: {err}", file=sys.stderr)
        sys.exit(1)
