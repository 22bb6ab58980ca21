"""Image denoising with gmopt from numpy: a worked example (docs/python.md).

A small grey image (bundled: made here from a few shapes, 8 grey levels) is corrupted by noise; each pixel is a node
whose label is its grey level, the unary cost is the squared difference to the noisy value, and a truncated linear
term between 4-connected neighbours keeps regions smooth without blurring their edges. TRW-S gives a labelling and a
lower bound (so we know how far from optimal it is at most), alpha-expansion another; both are written as PGM images.

    PYTHONPATH=build/release/python python3 examples/python/denoise.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

import gmopt

LEVELS = 8


def bundled_image(height=48, width=64):
    """A piecewise-constant test image: a background, a disc, a bar and a gradient strip; grey levels 0..7."""
    y, x = np.mgrid[0:height, 0:width]
    img = np.full((height, width), 1)
    img[(x - 20) ** 2 + (y - 24) ** 2 < 14 ** 2] = 6
    img[8:40, 40:50] = 3
    img[40:46, :] = (x[40:46, :] * LEVELS // width)
    return img


def denoise(noisy, smoothness=2.0, truncation=2.0):
    """The model: unary (noisy - level)^2, pairwise smoothness * min(|a - b|, truncation) on a 4-connected grid."""
    levels = np.arange(LEVELS, dtype=np.float64)
    unaries = (noisy[:, :, None] - levels[None, None, :]) ** 2  # (H, W, L), C-contiguous float64: not copied
    model = gmopt.grid_model(unaries, 4, truncated_linear=smoothness, truncation=truncation)
    return model, gmopt.trws(model, max_iterations=50), gmopt.alpha_expansion(model)


def write_pgm(path, img):
    grey = (np.clip(img, 0, LEVELS - 1) * (255 // (LEVELS - 1))).astype(np.uint8)
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (grey.shape[1], grey.shape[0]))
        f.write(grey.tobytes())


def main(out_dir="."):
    rng = np.random.default_rng(0)
    clean = bundled_image()
    noisy = clean + rng.normal(0.0, 1.2, size=clean.shape)
    model, t, e = denoise(noisy)
    h, w = clean.shape
    for name, r in (("trws", t), ("expansion", e)):
        wrong = np.mean(r.labeling.reshape(h, w) != clean)
        bound = " (bound %.1f, gap %.2f %%)" % (r.lower_bound, 100 * (r.energy - r.lower_bound) / r.energy) \
            if r.has_lower_bound else ""
        print("%-9s energy %.1f%s, %.1f %% of the pixels not at their true level, %.3f s" % (
            name, r.energy, bound, 100 * wrong, r.time_s))
    print("noisy image rounded: %.1f %% of the pixels wrong" % (100 * np.mean(np.rint(noisy) != clean)))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_pgm(out / "noisy.pgm", np.rint(noisy))
    write_pgm(out / "denoised_trws.pgm", t.labeling.reshape(h, w))
    write_pgm(out / "denoised_expansion.pgm", e.labeling.reshape(h, w))
    return clean, noisy, t, e


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
