"""UAI files from Python, and results equal to gmopt-solve's on the shared instances."""

import functools
import json
import os
import subprocess

import numpy as np
import pytest

import gmopt
from conftest import SHARED

INSTANCES = ["converted/triplepoint4-plain-ring.LG.gz", "converted/tsukuba.LG.gz", "uai2014-MAP/Grids_20.uai"]


def test_write_and_read_back_give_the_same_energies(tmp_path):
    rng = np.random.default_rng(9)
    u = rng.uniform(0, 3, size=(6, 3))
    m = gmopt.Model(u, [[0, 1], [1, 2], [3, 2], [4, 5]], pairwise=rng.uniform(0, 2, size=(4, 3, 3)))
    for name in ("model.uai", "model.LG"):
        gmopt.write_uai(m, str(tmp_path / name))
        back = gmopt.read_uai(str(tmp_path / name))
        for _ in range(20):
            x = rng.integers(0, 3, size=6)
            assert back.energy(x) == pytest.approx(m.energy(x), rel=1e-12, abs=1e-12)


def test_a_potts_file_becomes_a_potts_model():
    m = gmopt.read_uai(os.path.join(SHARED, "mrf", INSTANCES[0]))
    assert m.kind == "potts"
    assert gmopt.read_uai(os.path.join(SHARED, "mrf", INSTANCES[0]), detect_potts=False).kind == "table"


def test_malformed_and_missing_files_raise_naming_the_file(tmp_path):
    bad = tmp_path / "bad.uai"
    bad.write_text("MARKOV\n2\n2 x\n")
    with pytest.raises(ValueError, match="bad.uai:3"):
        gmopt.read_uai(str(bad))
    with pytest.raises(ValueError, match="nowhere.uai"):
        gmopt.read_uai(str(tmp_path / "nowhere.uai"))
    with pytest.raises(ValueError, match="is a directory"):
        gmopt.read_uai(str(tmp_path))
    with pytest.raises(ValueError, match="domain"):
        gmopt.read_uai(str(bad), domain="linear")


@functools.lru_cache(maxsize=None)
def read_once(path):
    return gmopt.read_uai(path)


@pytest.mark.parametrize("instance", INSTANCES)
@pytest.mark.parametrize("solver", ["trws", "icm", "expansion"])
def test_results_equal_gmopt_solve(instance, solver):
    assert "GMOPT_SOLVE" in os.environ, "ctest sets GMOPT_SOLVE to the build's gmopt-solve"
    path = os.path.join(SHARED, "mrf", instance)
    m = read_once(path)
    if solver == "trws":
        r = gmopt.trws(m, max_iterations=10, extract_every=10)
        args = ["--iterations", "10"]
    elif solver == "icm":
        r = gmopt.icm(m)
        args = []
    else:
        try:
            r = gmopt.alpha_expansion(m)
        except ValueError as e:  # not a metric: the command line must refuse it with the same message
            out = subprocess.run([os.environ["GMOPT_SOLVE"], "--solver", solver, path], capture_output=True, text=True)
            assert out.returncode != 0 and str(e) in out.stderr
            return
        args = []
    out = subprocess.run([os.environ["GMOPT_SOLVE"], "--solver", solver, *args, path], capture_output=True, text=True,
                         check=True)
    j = json.loads(out.stdout)
    assert r.energy == pytest.approx(j["energy"], rel=1e-12)
    assert r.status == j["status"]
    if r.has_lower_bound:
        assert r.lower_bound == pytest.approx(j["lower_bound"], rel=1e-12)
