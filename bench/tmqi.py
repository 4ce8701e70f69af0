#!/usr/bin/env python3
"""TMQI, the tone-mapped image quality index of H. Yeganeh and Z. Wang, "Objective quality assessment of tone-mapped
images", IEEE Transactions on Image Processing 22(2), 657-667, 2013, written from the paper (section II, Eq. 1-12)
and the constants its authors published with it.

    Q = a S^alpha + (1 - a) N^beta,      a = 0.8012, alpha = 0.3046, beta = 0.7088           (paper Eq. 12)

- S, structural fidelity (Eq. 1-8): at 5 scales (halved by a 2x2 mean each time), a local SSIM-like term between
  the HDR and the LDR luminance in an 11x11 Gaussian window (sigma 1.5): the local standard deviations pass through
  a visibility nonlinearity, a normal cumulative distribution of mean `128 / (1.4 CSF(f))` and spread a third of it
  (Mannos-Sakrison CSF at f = 16, 8, 4, 2, 1 cycles/degree), and the cross-correlation enters as in SSIM; the scales
  are combined by the weights [0.0448, 0.2856, 0.3001, 0.2363, 0.1333]. C1 = 0.01, C2 = 10.
- N, statistical naturalness (Eq. 9-11): the product of the LDR luminance's mean under a normal density
  (mean 115.94, spread 27.99) and the mean of its 11x11 block standard deviations, over 64.29, under a Beta(4.4, 10.1)
  density, each divided by its maximum.

Luminance is Y of Rec. 709 primaries: of the linear HDR RGB, rescaled to [0, 2^32 - 1], and of the LDR's 8-bit code
values as they are (as the authors' implementation does). Images must be at least 176 px on each side (5 scales of
an 11-px window).

    tmqi.py HDR.pfm LDR.png [LDR.png ...]      one line per LDR: Q S N
    tmqi.py --self-test                        the hand-computed cases below
"""

import math
import sys

import numpy as np
from scipy.special import erf

A, ALPHA, BETA = 0.8012, 0.3046, 0.7088
SCALE_WEIGHTS = [0.0448, 0.2856, 0.3001, 0.2363, 0.1333]
C1, C2 = 0.01, 10.0
MEAN_MU, MEAN_SIGMA = 115.94, 27.99
STD_A, STD_B, STD_SCALE = 4.4, 10.1, 64.29
Y_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])


def luminance(rgb):
    """Y of Rec. 709 primaries; a single-channel image is taken as Y already."""
    rgb = np.asarray(rgb, dtype=np.float64)
    return rgb if rgb.ndim == 2 else rgb[..., :3] @ Y_WEIGHTS


def gaussian_window(size=11, sigma=1.5):
    r = np.arange(size) - (size - 1) / 2
    g = np.exp(-(r * r) / (2 * sigma * sigma))
    w = np.outer(g, g)
    return w / w.sum()


def filter_valid(img, window):
    """The correlation of `img` with `window` where the window lies wholly inside (MATLAB's filter2 'valid')."""
    k = window.shape[0]
    g = window[:, k // 2] / window[:, k // 2].sum()  # the Gaussian window is separable: outer(g, g)
    rows = sum(g[i] * img[i : img.shape[0] - k + 1 + i, :] for i in range(k))
    return sum(g[j] * rows[:, j : img.shape[1] - k + 1 + j] for j in range(k))


def csf(f):
    """Mannos and Sakrison's contrast sensitivity at f cycles/degree, as scaled in the TMQI paper (Eq. 5)."""
    return 100 * 2.6 * (0.0192 + 0.114 * f) * math.exp(-((0.114 * f) ** 1.1))


def normcdf(x, mu, sigma):
    return 0.5 * (1 + erf((x - mu) / (sigma * math.sqrt(2))))


def local_structure(hdr, ldr, f, window):
    """Mean of the local structural fidelity map at one scale of spatial frequency f (Eq. 1-6)."""
    mu1, mu2 = filter_valid(hdr, window), filter_valid(ldr, window)
    s1 = np.sqrt(np.maximum(filter_valid(hdr * hdr, window) - mu1 * mu1, 0))
    s2 = np.sqrt(np.maximum(filter_valid(ldr * ldr, window) - mu2 * mu2, 0))
    s12 = filter_valid(hdr * ldr, window) - mu1 * mu2
    mu = 128 / (1.4 * csf(f))
    p1, p2 = normcdf(s1, mu, mu / 3), normcdf(s2, mu, mu / 3)
    s_map = (2 * p1 * p2 + C1) / (p1 * p1 + p2 * p2 + C1) * (s12 + C2) / (s1 * s2 + C2)
    return float(s_map.mean())


def halve(img):
    """A 2x2 mean (edges mirrored) sampled at every second pixel."""
    p = np.pad(img, ((0, 1), (0, 1)), mode="symmetric")
    return ((p[:-1, :-1] + p[1:, :-1] + p[:-1, 1:] + p[1:, 1:]) / 4)[::2, ::2]


def structural_fidelity(l_hdr, l_ldr):
    window = gaussian_window()
    hdr = np.asarray(l_hdr, dtype=np.float64)
    lo, hi = hdr.min(), hdr.max()
    hdr = np.round((2**32 - 1) / (hi - lo)) * (hdr - lo) if hi > lo else np.zeros_like(hdr)
    ldr = np.asarray(l_ldr, dtype=np.float64)
    locals_ = []
    f = 32
    for _ in SCALE_WEIGHTS:
        f /= 2
        locals_.append(local_structure(hdr, ldr, f, window))
        hdr, ldr = halve(hdr), halve(ldr)
    return float(np.prod([max(s, 0.0) ** w for s, w in zip(locals_, SCALE_WEIGHTS)])), locals_


def beta_pdf(x, a, b):
    if not 0 < x < 1:
        return 0.0
    return math.exp((a - 1) * math.log(x) + (b - 1) * math.log(1 - x) - math.lgamma(a) - math.lgamma(b) + math.lgamma(a + b))


def block_std_mean(l_ldr, block=11):
    """The mean over the image of each pixel's 11x11 block standard deviation (blocks from the top left, the last
    ones zero-padded, as MATLAB's blkproc pads them; sample standard deviation)."""
    img = np.asarray(l_ldr, dtype=np.float64)
    h, w = img.shape
    ph, pw = -h % block, -w % block
    p = np.pad(img, ((0, ph), (0, pw)))
    b = p.reshape(p.shape[0] // block, block, p.shape[1] // block, block).swapaxes(1, 2).reshape(-1, block * block)
    stds = b.std(axis=1, ddof=1).reshape(p.shape[0] // block, p.shape[1] // block)
    per_pixel = np.repeat(np.repeat(stds, block, axis=0), block, axis=1)
    return float(per_pixel.mean())


def statistical_naturalness(l_ldr):
    u = float(np.mean(l_ldr))
    sig = block_std_mean(l_ldr)
    mode = (STD_A - 1) / (STD_A + STD_B - 2)
    pc = beta_pdf(sig / STD_SCALE, STD_A, STD_B) / beta_pdf(mode, STD_A, STD_B)
    pb = math.exp(-((u - MEAN_MU) ** 2) / (2 * MEAN_SIGMA**2))
    return pb * pc


def tmqi(hdr_rgb, ldr_rgb):
    """(Q, S, N) of an LDR picture (8-bit code values) of an HDR scene (linear RGB or luminance)."""
    l_hdr, l_ldr = luminance(hdr_rgb), luminance(ldr_rgb)
    if l_hdr.shape != l_ldr.shape:
        raise ValueError(f"sizes differ: HDR {l_hdr.shape}, LDR {l_ldr.shape}")
    if min(l_hdr.shape) < 176:
        raise ValueError(f"too small for 5 scales of an 11-px window: {l_hdr.shape}")
    s, _ = structural_fidelity(l_hdr, l_ldr)
    n = statistical_naturalness(l_ldr)
    return A * s**ALPHA + (1 - A) * n**BETA, s, n


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        channels = 3 if kind == b"PF" else 1
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4", count=w * h * channels)
    img = data.reshape(h, w, channels) if channels == 3 else data.reshape(h, w)
    return np.flipud(img).astype(np.float64)  # PFM rows run bottom to top


def read_ldr(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def self_test():
    """Cases small enough to compute by hand."""
    n = 176
    # Constant pictures: every local deviation is 0, so each scale's map is (2p^2 + C1)/(2p^2 + C1) * C2/C2 = 1 and
    # S = 1; a block deviation of 0 has Beta density 0, so N = 0 and Q = a = 0.8012.
    q, s, nat = tmqi(np.full((n, n), 5.0), np.full((n, n), 116.0))
    assert abs(s - 1) < 1e-12 and nat == 0 and abs(q - 0.8012) < 1e-12, (q, s, nat)
    # Naturalness by hand: columns alternating 100, 132 over 176 = 16 blocks of 11 columns. Every block holds 6
    # columns of one value and 5 of the other: 66 and 55 of 121 samples 32 apart, whose sample deviation is
    # 32 sqrt(p q n / (n - 1)) with p = 6/11, q = 5/11, n = 121: 16.0666.
    cols = np.where(np.arange(n) % 2 == 0, 100.0, 132.0)
    ldr = np.tile(cols, (n, 1))
    expected_sig = 32 * math.sqrt((6 / 11) * (5 / 11) * 121 / 120)
    assert abs(block_std_mean(ldr) - expected_sig) < 1e-9, block_std_mean(ldr)
    mean = ldr.mean()  # 116 exactly: half the columns each
    assert mean == 116.0
    pb = math.exp(-((116 - 115.94) ** 2) / (2 * 27.99**2))
    mode = 3.4 / 12.5
    x = expected_sig / 64.29
    pc = (x / mode) ** 3.4 * ((1 - x) / (1 - mode)) ** 9.1
    assert abs(statistical_naturalness(ldr) - pb * pc) < 1e-12, (statistical_naturalness(ldr), pb * pc)
    # An LDR that is an increasing affine copy of the HDR has a cross-correlation of 1 (sigma12 = sigma1 sigma2):
    # with both deviations far above the visibility threshold (p = 1) every map value is 1, so S = 1.
    rng = np.random.default_rng(7)
    hdr = rng.uniform(0, 1, (n, n))
    s, per_scale = structural_fidelity(hdr, 20 + 200 * (hdr - hdr.min()) / (hdr.max() - hdr.min()))
    assert all(abs(v - 1) < 1e-3 for v in per_scale[:2]), per_scale
    # And a negated copy has a cross-correlation of -1: the map is (-sigma1 sigma2 + C2)/(sigma1 sigma2 + C2) < 0,
    # clamped to 0 in the product.
    s_neg, per_neg = structural_fidelity(hdr, 220 - 200 * (hdr - hdr.min()) / (hdr.max() - hdr.min()))
    assert per_neg[0] < -0.9 and s_neg == 0.0, per_neg
    print("tmqi self-test: 6 passed, 0 failed")


if __name__ == "__main__":
    if sys.argv[1:] == ["--self-test"]:
        self_test()
    elif len(sys.argv) >= 3:
        scene = read_pfm(sys.argv[1])
        for path in sys.argv[2:]:
            q, s, nat = tmqi(scene, read_ldr(path))
            print(f"{q:.4f} {s:.4f} {nat:.4f} {path}")
    else:
        sys.exit(__doc__)
