"""The benchmark script of issue 8 (bench/run_bench.py) works, and its force check has teeth.

Tiny runs only (a few hundred elements, 20 steps): these tests prove that the script runs every
configuration, parses LAMMPS's timing breakdown and writes its JSON, and that the dm2 forces
agree with the independent numpy computation of bench/forcecheck.py. No timing is asserted.
The report mode (--report) is run on the committed bench/results.json: its tables are those of
bench/README.md, and --merge keeps them.
"""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

BENCH_CONFIGS = {"dm2_paper", "dm2_full", "lj", "gran", "bpm"}
README_BLOCK = re.compile(r"<!-- python bench/run_bench.py --report -->\n(.*?)\n<!-- end -->",
                          re.S)


@pytest.fixture(scope="module")
def forcecheck(repo_root):
    sys.path.insert(0, str(repo_root / "bench"))
    import forcecheck as module
    yield module
    sys.path.remove(str(repo_root / "bench"))


def run_bench(repo_root, env, tmp_path, *extra):
    """run_bench.py on 300 elements, 20 steps; the results file it rewrites held an
    "impact_scale" section (bench/impact_scale.py's), which must be kept."""
    out = tmp_path / "results.json"
    kept = {"meta": {"date": "d", "git": "g", "command": "c"}, "runs": []}
    out.write_text(json.dumps({"impact_scale": kept, "runs": []}))
    cmd = [sys.executable, str(repo_root / "bench" / "run_bench.py"), "--sizes", "300",
           "--steps", "20", "--rounds", "1", "--out", str(out), "--workdir",
           str(tmp_path / "work"), *extra]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout[-4000:]}\n{proc.stderr[-3000:]}"
    res = json.loads(out.read_text())
    assert res["impact_scale"] == kept
    return proc.stdout, res


def bench_report(repo_root, *args):
    """stdout of `run_bench.py --report ...` (no LAMMPS run)."""
    cmd = [sys.executable, str(repo_root / "bench" / "run_bench.py"), "--report", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=repo_root)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


def test_bench_keeps_one_results_file(repo_root):
    """bench/ has one results file, run_bench.py's default --out (history is in git)."""
    assert [p.name for p in (repo_root / "bench").glob("*.json")] == ["results.json"]


def test_report_tables_of_results_json(repo_root):
    """--report (default bench/results.json) prints a row for every geometry, size and rank
    count measured, a column for every configuration, and the ratios with their verdicts."""
    res = json.loads((repo_root / "bench" / "results.json").read_text())
    text = bench_report(repo_root)
    assert text.startswith("Figures of `bench/results.json`")
    tables = [t for t in text.split("\n\n") if t.startswith("| geometry")]
    assert len(tables) >= 4      # times, targets, 2-rank speed-ups, memory
    times = tables[0].splitlines()
    configs = {r["config"] for r in res["runs"]}       # with the [base] variants, if any
    assert all(f" {n} " in times[0] for n in ("dm2 paper", "dm2 full+heat", "lj/cut"))
    assert times[0].count("|") - 1 == 4 + len(configs)
    cases = {(r["geometry"], r["natoms"], r["np"]) for r in res["runs"]}
    assert len(times) == 2 + len(cases)
    for geo, n, np_ in cases:
        assert any(ln.startswith(f"| {geo} | {n:,} |") and f"| {np_} |" in ln for ln in times)
    targets = tables[1]
    assert "paper Pair / lj/cut <= 2" in targets and ("PASS" in targets or "MISS" in targets)
    text_full = bench_report(repo_root, "--format", "text")
    assert "Headline ratios" in text_full and "Modify" in text_full


def test_readme_tables_are_the_report(repo_root):
    """bench/README.md shows the tables of `run_bench.py --report`, as that command prints them
    now: after re-measuring, paste its output between the markers."""
    readme = (repo_root / "bench" / "README.md").read_text()
    (block,) = README_BLOCK.findall(readme)
    assert block.strip() == bench_report(repo_root).strip()


def test_merge_keeps_the_figures(repo_root, tmp_path):
    """--merge of the results file writes a file whose tables are the same (only the header of
    where they come from changes)."""
    merged = tmp_path / "merged.json"
    cmd = [sys.executable, str(repo_root / "bench" / "run_bench.py"), "--merge",
           str(repo_root / "bench" / "results.json"), "--out", str(merged)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]

    def tables(text):
        return text[text.index("Pair / whole step"):]
    assert tables(bench_report(repo_root, str(merged))) == tables(bench_report(repo_root))


@pytest.mark.parametrize("model", ["paper", "full"])
def test_force_check_agrees_to_round_off(dm2_env, forcecheck, model):
    res = forcecheck.check_forces(model, env=dm2_env)
    assert res["passed"], forcecheck.format_result(res)
    assert res["max_rel"] < 1e-11
    snaps = {s["label"]: s for s in res["snapshots"]}
    assert snaps["setup"]["nlinks_lammps"] == snaps["setup"]["nlinked_numpy"] > 0
    if model == "full":
        # the displaced configuration exercises contacts, the tension cap and broken links
        d = snaps["displaced"]
        assert d["ncontact"] > 0 and d["ncapped"] > 0 and d["broken_lammps"] > 0
        assert res["snapshots"][0]["max_rel_torque"] < 1e-11
    else:
        assert "after 20 steps" in snaps


@pytest.mark.parametrize("model", ["paper", "full"])
def test_fast_path_check_agrees_to_round_off(dm2_env, forcecheck, model):
    """The benchmark's check of the inline loop against the general law (forces and torques
    of a step of a run) passes, with a round-off-sized difference, and sees non-zero forces
    (and torques for the full model)."""
    res = forcecheck.check_fastpath(model, env=dm2_env)
    assert res["passed"], forcecheck.format_fastpath(res)
    assert res["natoms"] == 168 and res["steps"] == 20


def test_force_check_two_ranks(dm2_env, forcecheck):
    res = forcecheck.check_forces("paper", np_=2, steps=10, env=dm2_env)
    assert res["passed"], forcecheck.format_result(res)


def test_force_check_detects_a_wrong_force(dm2_env, forcecheck, monkeypatch):
    """A damping coefficient wrong by 1e-8 in the reference makes the check fail."""
    original = forcecheck.reference_forces

    def wrong(atoms, box, periodic, c, links, **kw):
        c = dict(c, cn=c["cn"] * (1.0 + 1e-8))
        return original(atoms, box, periodic, c, links, **kw)

    monkeypatch.setattr(forcecheck, "reference_forces", wrong)
    res = forcecheck.check_forces("paper", steps=0, env=dm2_env)
    assert not res["passed"] and res["max_rel"] > 1e-10


def test_bench_tiny_lattice_every_configuration(repo_root, dm2_env, tmp_path):
    text, res = run_bench(repo_root, dm2_env, tmp_path, "--geometries", "lattice")
    assert "Headline ratios" in text and ("PASS" in text or "MISS" in text)
    # the force check against numpy and the fast-path check (inline loop vs general law)
    checks = [(c.get("kind", "force"), c["model"]) for c in res["force_check"]]
    assert checks == [("force", "paper"), ("fastpath", "paper"), ("force", "full"),
                      ("fastpath", "full")]
    assert all(c["passed"] for c in res["force_check"])
    assert "inline loop vs general law" in text
    runs = {(r["config"], r["np"]): r for r in res["runs"]}
    # dm2 on 2 ranks, and the stock lj/cut and gran/hooke/history as the machine's reference
    assert set(runs) == {(c, 1) for c in BENCH_CONFIGS} | {
        (c, 2) for c in ("dm2_paper", "dm2_full", "lj", "gran")}
    assert "2-rank speed-up of the stock styles on this machine" in text
    for (cfg, np_), r in runs.items():
        assert r["steps"] == 20 and r["nprocs"] == np_
        assert 250 <= r["natoms"] <= 350
        assert r["loop"] > 0.0 and r["sections"]["Pair"] >= 0.0
        assert r["mem_rank_mb"][1] > 0.0 and r["max_rss_mb"] > 0.0
        if cfg == "bpm":
            assert r["sections"]["Bond"] > 0.0
            assert r["thermo_last"]["c_tb"] == pytest.approx(6 * r["natoms"], rel=1e-9)
        if cfg.startswith("dm2"):
            # every element linked to its six neighbours, none broken at 20 m/s in 20 steps
            assert r["thermo_last"]["c_dm2[4]"] == 3 * r["natoms"]
            assert r["thermo_last"]["c_dm2[2]"] == 0
    for s in res["summary"]:
        assert s["pair_ns"] > 0.0 and s["step_ns"] >= s["pair_ns"]
    (row,) = res["ratios"]
    assert set(row["values"]) >= {"paper_pair_vs_lj", "paper_pair_vs_gran", "full_step_vs_gran",
                                  "speedup_2ranks", "bytes_per_element"}


def test_bench_polycrystal_path(repo_root, dm2_env, tmp_path, run_lmp):
    """A specimen in write_data format (atom_style sphere, a lattice with a hole) is replicated,
    made periodic and run with every configuration."""
    made = run_lmp(f"""
units si
dimension 2
boundary p s p
atom_style sphere
lattice custom 1e-6 a1 1 0 0 a2 0 1.7320508075688772 0 a3 0 0 1 basis 0 0 0 basis 0.5 0.5 0
region box block 0 12 0 7 -0.5 0.5
create_box 1 box
create_atoms 1 box
region hole cylinder z 6e-6 6e-6 2.5e-6 INF INF units box
delete_atoms region hole
set type 1 diameter 1e-6
set type 1 mass 7.734e-9
write_data {tmp_path / 'specimen.data'}
""").check()
    assert "write_data" in made.log
    text, res = run_bench(repo_root, dm2_env, tmp_path, "--geometries", "poly", "--polycrystal",
                          str(tmp_path / "specimen.data"), "--np2", "", "--no-check")
    runs = {r["config"]: r for r in res["runs"]}
    assert set(runs) == BENCH_CONFIGS
    (n,) = {r["natoms"] for r in runs.values()}
    elements = res["meta"]["polycrystal"]["elements"]
    assert n % elements == 0 and n // elements >= 2     # replicated to ~300 elements
    for r in runs.values():
        assert r["loop"] > 0.0 and r["steps"] == 20
    # no link across the periodic gap in y: dm2 links and BPM bonds agree
    assert runs["dm2_paper"]["thermo_last"]["c_dm2[4]"] == runs["bpm"]["thermo_last"]["c_tb"] / 2


# ------------------------------------------------------------------------------------------
# bench/impact_scale.py: the impact's cost by size (issue 17). No timing is asserted: the
# replicated specimens are checked (copies, grains, links) and the figures are checked to be
# the log's own numbers.


def write_lattice_specimen(path, nx=12, ny=9, d=1.0e-6):
    """A specimen data file as the builder writes it (Atoms # sphere, props # mol temperature):
    a dense hexagonal lattice periodic in x (nx columns of d), ny rows, two grains. With ny odd
    the top row lies straight above the bottom row: stacked copies D apart would link."""
    pts = [((i + 0.5 * (j % 2)) * d, (j * 3 ** 0.5 / 2 + 2) * d) for j in range(ny)
           for i in range(nx)]
    n = len(pts)
    dens = 7.734e-9 / (3.141592653589793 * (0.5 * d) ** 2)
    with open(path, "w") as fh:
        fh.write(f"test specimen\n\n{n} atoms\n2 atom types\n\n0 {nx * d!r} xlo xhi\n"
                 f"0 {(ny + 4) * d!r} ylo yhi\n-5e-07 5e-07 zlo zhi\n\nAtoms # sphere\n\n")
        for k, (x, y) in enumerate(pts, 1):
            fh.write(f"{k} 1 {d!r} {dens!r} {x!r} {y!r} 0\n")
        fh.write("\nprops # mol temperature\n\n")
        for k, (x, y) in enumerate(pts, 1):
            fh.write(f"{k} {1 if x < 0.5 * nx * d else 2} 300\n")
    return n


@pytest.fixture(scope="module")
def impact_scale(repo_root):
    sys.path.insert(0, str(repo_root / "bench"))
    import impact_scale as module
    yield module
    sys.path.remove(str(repo_root / "bench"))


def test_impact_scale_replicates_the_specimen(impact_scale, tmp_path):
    """write_replicated: a x b copies, grains renumbered per copy, temperatures kept; side by
    side copies continue the periodic lattice (nearest neighbours d), stacked copies are
    GAP = 1.02 d apart (no link spans it)."""
    n0 = write_lattice_specimen(tmp_path / "s.data")
    box, atoms, props = impact_scale.read_specimen_data(tmp_path / "s.data")
    assert len(atoms) == n0 == 108
    n = impact_scale.write_replicated(box, atoms, props, 2, 3, 2, 1, tmp_path / "r.data")
    assert n == 6 * n0
    _, ra, rp = impact_scale.read_specimen_data(tmp_path / "r.data")
    assert sorted(set(rp[:, 1].astype(int))) == list(range(1, 13))        # 2 grains x 6 copies
    assert np.all(rp[:, 2] == 300)
    links0, _ = lattice_pairs(atoms[:, 4:6], 12e-6)
    links, r = lattice_pairs(ra[:, 4:6], 3 * 12e-6)
    assert r.min() == pytest.approx(1e-6, rel=1e-12)
    # a strip of 9 rows periodic in x: 12 pairs in each row, 24 between each two rows
    assert links0 == 12 * 9 + 24 * 8
    assert links == 6 * links0
    y = ra[:, 5]
    below, above = y < 8.4e-6, y > 8.4e-6     # the two stacked copies (7.9 and 8.9 um)
    assert below.sum() == above.sum() == 3 * n0
    assert y[above].min() - y[below].max() == pytest.approx(impact_scale.GAP, rel=1e-9)
    assert r[below][:, above].min() == pytest.approx(impact_scale.GAP, rel=1e-9)


def lattice_pairs(x, lx, cut=1.005e-6):
    """Pairs closer than `cut` (periodic in x, period lx) and the distance matrix."""
    dx = x[:, None, 0] - x[None, :, 0]
    dx -= lx * np.round(dx / lx)
    r = np.hypot(dx, x[:, None, 1] - x[None, :, 1])
    np.fill_diagonal(r, np.inf)
    return int((r < cut).sum()) // 2, r


def test_impact_scale_runs_and_keeps_the_results_file(impact_scale, repo_root, dm2_env,
                                                      tmp_path):
    """Two sizes of a lattice specimen, 20 steps, 1 rank: the links of the copies are a x b
    times the specimen's (nothing spans a gap, each copy links as the specimen), each figure is
    its log's Loop time over atoms x steps, and the section goes into the results file, the
    rest of which is kept (run_bench.py --report prints it)."""
    write_lattice_specimen(tmp_path / "s.data")
    results = tmp_path / "results.json"
    results.write_text(json.dumps({"runs": [], "other": 1}))
    cmd = [sys.executable, str(repo_root / "bench" / "impact_scale.py"), "--specimen2d",
           str(tmp_path / "s"), "--sizes", "100", "400", "--steps", "20", "--np", "1",
           "--workdir", str(tmp_path / "work"), "--out", str(results)]
    proc = subprocess.run(cmd, env=dm2_env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    res = json.loads(results.read_text())
    assert res["other"] == 1 and res["runs"] == []
    runs = res["impact_scale"]["runs"]
    assert [r["elements"] for r in runs] == [108, 432]
    one, four = runs
    assert four["links"] == 4 * one["links"] > 0
    for r in runs:
        assert r["steps"] == 20 and r["natoms"] > r["elements"]        # the wall's elements
        assert r["ns_per_element_step"] == pytest.approx(
            r["loop"] / (r["natoms"] * r["steps"]) * 1e9, rel=1e-12)
        assert len(r["rss_mb"]) == 1 and r["rss_mb"][0] > 10
    text = subprocess.run([sys.executable, str(repo_root / "bench" / "impact_scale.py"),
                           "--report", str(results)], capture_output=True, text=True).stdout
    assert text.count("| 2D |") == 2 and "resident memory grows by" in text
