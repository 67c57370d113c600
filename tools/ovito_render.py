#!/usr/bin/env python3
"""Render one frame of a DM2 impact run (inputs/impact.in) with OVITO, coloured by u_y or vy.

OVITO's Python module (``pip install ovito``) lives in a venv of its own, not in the project's
(.venv): the recipe is in tools/dm2tools/README.md (OVITO), with the Debian packages a
headless machine needs for rendering (libvulkan1, mesa-vulkan-drivers)::

    python3 -m venv ~/.cache/dm2/ovito-venv && ~/.cache/dm2/ovito-venv/bin/pip install ovito
    ~/.cache/dm2/ovito-venv/bin/python tools/ovito_render.py out/impact_89 -o uy.png
    ~/.cache/dm2/ovito-venv/bin/python tools/ovito_render.py out/impact_89 --color vy --time 40

The run's dump (dump.bin, the LAMMPS binary dump the decks write, or the text
dump.lammpstrj.gz of -var dump_format text) is read as OVITO reads any LAMMPS dump: the element radius
from its ``radius`` column (dumps written before that column: d/2 of run.json), ``mol`` as the
Molecule Identifier (the grain), the cell flagged 2D for a 2D run (no LAMMPS dump says so).
``--color uy`` is the displacement along y since the first frame (OVITO's Calculate
displacements), ``vy`` the velocity; any other name is a property of the dump as OVITO names it
(``temp``, ``press``, ``Molecule Identifier``, ...).

``--breaks`` writes, in place of a picture, ``breaks.lammpstrj`` beside the run's
``breaks.dump``: the broken links as points (a LAMMPS custom dump, one frame per breaks.dump
block holding every break up to that step), which OVITO (or any dump reader) opens on its own
with no column mapping. It needs no OVITO (the standard library only)::

    python3 tools/ovito_render.py --breaks out/impact_89

``--info`` prints, as JSON, what OVITO made of the dump (particle count, properties, radius,
2D flag), for the tests.
"""

import argparse
import gzip
import json
import sys
from pathlib import Path

DUMP_NAMES = ("dump.bin", "dump.lammpstrj.gz", "dump.lammpstrj")    # as dm2tools.rundir
BREAK_COLUMNS = ("time", "id1", "id2", "x", "y", "z", "gb", "kind")


def run_files(run):
    run = Path(run)
    meta = json.loads((run / "run.json").read_text())
    for name in DUMP_NAMES:
        if (run / name).is_file():
            return run / name, meta
    raise SystemExit(f"ovito_render: {run} has no {' or '.join(DUMP_NAMES)}")


# ------------------------------------------------------------------------------------------
# breaks.dump (dump local) -> breaks.lammpstrj (the breaks as points, a custom dump)

def read_break_blocks(path):
    """[(step, box lines, names, rows)] of a ``dump local`` file, its whole blocks."""
    opener = gzip.open if str(path).endswith(".gz") else open
    blocks = []
    with opener(path, "rt") as f:
        lines = iter(f)
        for line in lines:
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            try:
                step = int(next(lines))
                assert next(lines).startswith("ITEM: NUMBER OF")
                n = int(next(lines))
                box_head = next(lines)
                assert box_head.startswith("ITEM: BOX BOUNDS")
                box = [next(lines) for _ in range(3)]
                names = next(lines).split()[2:]
                rows = [next(lines).split() for _ in range(n)]
            except (StopIteration, ValueError, AssertionError):
                break                                   # a block cut short: the whole ones
            if any(len(r) != len(names) for r in rows):
                break
            blocks.append((step, [box_head] + box, names, rows))
    return blocks


def write_breaks_points(breaks, out, radius):
    """Write the breaks of ``breaks`` (breaks.dump) to ``out`` as a LAMMPS custom dump of
    points (``id x y z radius time id1 id2 gb kind``; ids count the breaks from 1), every
    frame holding the breaks up to its step. Returns the number of breaks."""
    blocks = read_break_blocks(breaks)
    if not blocks:
        raise SystemExit(f"ovito_render: {breaks} has no whole block (no 'ITEM: ENTRIES')")
    names = blocks[-1][2]
    cols = ([names.index(c) for c in BREAK_COLUMNS] if all(c in names for c in BREAK_COLUMNS)
            else list(range(len(BREAK_COLUMNS))))
    done = []
    with open(out, "w") as f:
        for step, box, _, rows in blocks:
            for r in rows:
                v = [r[c] for c in cols]
                done.append(f"{len(done) + 1} {v[3]} {v[4]} {v[5]} {radius:.9g} {v[0]} "
                            f"{v[1]} {v[2]} {v[6]} {v[7]}\n")
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(done)}\n")
            f.writelines(box)
            f.write("ITEM: ATOMS id x y z radius time id1 id2 gb kind\n")
            f.writelines(done)
    return len(done)


# ------------------------------------------------------------------------------------------
# OVITO

def pipeline_of(run):
    """The OVITO pipeline of a run's dump: radius, 2D flag; returns (pipeline, run.json)."""
    from ovito.io import import_file
    dump, meta = run_files(run)
    pipeline = import_file(str(dump))
    d = float(meta.get("d", 1.0e-6))
    two_d = int(meta.get("dim", 2)) == 2

    def dm2_setup(frame, data):
        if "Radius" not in data.particles:
            # a dump written before the radius column: every element is d across
            import numpy as np
            data.particles_.create_property("Radius", data=np.full(data.particles.count,
                                                                   0.5 * d))
        if two_d:
            data.cell_.is2D = True

    pipeline.modifiers.append(dm2_setup)
    return pipeline, meta


def frame_index(pipeline, meta, frame=None, time_ns=None):
    n = pipeline.source.num_frames
    if time_ns is not None:
        every = int(meta.get("dump_every", 1)) * float(meta.get("dt", 1.0e-11))
        frame = int(round(time_ns * 1.0e-9 / every))
    frame = n - 1 if frame is None else frame
    if frame < 0:
        frame += n
    if not 0 <= frame < n:
        raise SystemExit(f"ovito_render: frame {frame} is not in 0..{n - 1}")
    return frame


def info(run, frame):
    pipeline, meta = pipeline_of(run)
    data = pipeline.compute(frame_index(pipeline, meta, frame))
    radius = data.particles["Radius"]
    return {"frames": pipeline.source.num_frames, "count": data.particles.count,
            "properties": list(data.particles.keys()), "is2D": bool(data.cell.is2D),
            "radius_min": float(min(radius)), "radius_max": float(max(radius)),
            "molecules": len(set(int(m) for m in data.particles["Molecule Identifier"]))
            if "Molecule Identifier" in data.particles else 0}


def renderer_of(name):
    import ovito.vis
    cls = getattr(ovito.vis, {"opengl": "OpenGLRenderer", "tachyon": "TachyonRenderer"}
                  .get(name, name), None)
    if cls is None:
        raise SystemExit(f"ovito_render: OVITO has no renderer {name}")
    return cls()


def render(run, out, color="uy", frame=None, time_ns=None, size=(1200, 900),
           renderer="opengl", legend=True):
    import numpy as np
    from ovito.modifiers import CalculateDisplacementsModifier, ColorCodingModifier
    from ovito.vis import ColorLegendOverlay, Viewport

    pipeline, meta = pipeline_of(run)
    frame = frame_index(pipeline, meta, frame, time_ns)
    if color == "uy":
        pipeline.modifiers.append(CalculateDisplacementsModifier(
            reference_frame=0, minimum_image_convention=True))
        prop, title = "Displacement.Y", "u_y (m)"
    elif color == "vy":
        prop, title = "Velocity.Y", "v_y (m/s)"
    else:
        prop, title = color, color
    # the colour range: the specimen's (type 1; the frozen wall is type 2) 1st to 99th
    # percentile, symmetric about 0 for u_y and v_y
    data = pipeline.compute(frame)
    name, _, comp = prop.partition(".")
    if name not in data.particles:
        raise SystemExit(f"ovito_render: the dump has no {name} (has: "
                         f"{', '.join(data.particles.keys())})")
    values = np.asarray(data.particles[name])
    if comp:
        values = values[:, "XYZ".index(comp)]
    if "Particle Type" in data.particles:
        body = np.asarray(data.particles["Particle Type"]) == 1
        if body.any():
            values = values[body]
    lo, hi = np.percentile(values, [1, 99])
    if color in ("uy", "vy"):
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    if hi <= lo:
        hi = lo + 1e-30
    coding = ColorCodingModifier(property=prop, start_value=float(lo), end_value=float(hi),
                                 gradient=ColorCodingModifier.Rainbow())
    pipeline.modifiers.append(coding)
    pipeline.add_to_scene()
    vp = Viewport(type=Viewport.Type.Top)
    vp.zoom_all(size=size)
    if legend:
        from ovito.qt_compat import QtCore
        flags = QtCore.Qt.AlignmentFlag
        vp.overlays.append(ColorLegendOverlay(
            modifier=coding, title=title, format_string="%.3g",
            alignment=flags.AlignRight | flags.AlignVCenter,
            orientation=QtCore.Qt.Orientation.Vertical, legend_size=0.5))
    vp.render_image(size=size, filename=str(out), background=(1.0, 1.0, 1.0), frame=frame,
                    renderer=renderer_of(renderer))
    pipeline.remove_from_scene()
    return {"frame": frame, "property": prop, "range": [float(lo), float(hi)],
            "count": data.particles.count, "png": str(out)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="run directory (run.json, dump.bin or dump.lammpstrj.gz), e.g. out/impact_89")
    ap.add_argument("-o", "--out", help="PNG to write (default <run>/ovito_<color>.png)")
    ap.add_argument("--color", default="uy",
                    help="uy (displacement along y since frame 0, default), vy, or a property")
    ap.add_argument("--frame", type=int, help="frame index (default the last; -1 the last)")
    ap.add_argument("--time", type=float, help="the frame nearest this time (ns)")
    ap.add_argument("--size", type=int, nargs=2, default=(1200, 900), metavar=("W", "H"))
    ap.add_argument("--renderer", default="opengl",
                    help="opengl (default; headless: Vulkan, see the README) or tachyon "
                         "(software ray tracer)")
    ap.add_argument("--no-legend", action="store_true", help="no colour legend")
    ap.add_argument("--info", action="store_true",
                    help="print what OVITO reads of the dump (JSON), render nothing")
    ap.add_argument("--breaks", action="store_true",
                    help="write <run>/breaks.lammpstrj (the breaks as points), render nothing")
    args = ap.parse_args(argv)
    run = Path(args.run)
    if args.breaks:
        meta = json.loads((run / "run.json").read_text())
        out = Path(args.out) if args.out else run / "breaks.lammpstrj"
        n = write_breaks_points(run / "breaks.dump", out, 0.25 * float(meta.get("d", 1e-6)))
        print(f"{out}: {n} breaks")
        return 0
    if args.info:
        print(json.dumps(info(run, args.frame)))
        return 0
    out = Path(args.out) if args.out else run / f"ovito_{args.color}.png"
    result = render(run, out, args.color, args.frame, args.time, tuple(args.size),
                    args.renderer, not args.no_legend)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
