"""The worked example of docs/python.md runs and denoises."""

import importlib.util
import os

import numpy as np

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "denoise.py")


def test_the_denoising_example_recovers_the_image(tmp_path):
    spec = importlib.util.spec_from_file_location("denoise", EXAMPLE)
    denoise = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(denoise)
    clean, noisy, t, e = denoise.main(str(tmp_path))
    assert np.mean(np.rint(noisy) != clean) > 0.5
    for r in (t, e):
        assert np.mean(r.labeling.reshape(clean.shape) != clean) < 0.15
    assert t.energy - t.lower_bound <= 1e-3 * t.energy
    for name in ("noisy.pgm", "denoised_trws.pgm", "denoised_expansion.pgm"):
        assert (tmp_path / name).read_bytes().startswith(b"P5\n64 48\n255\n")
