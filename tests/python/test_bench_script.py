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
    out = tmp_path / "results.json"
    cmd = [sys.executable, str(repo_root / "bench" / "run_bench.py"), "--sizes", "300",
           "--steps", "20", "--rounds", "1", "--out", str(out), "--workdir",
           str(tmp_path / "work"), *extra]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout[-4000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout, json.loads(out.read_text())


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
