"""Print how closely handyman's engine agrees with the committed Octave goldens.

Usage, from the repository root::

    python tests/data/octave/agreement.py

One line per case: the rows where no rule fired (Octave NaN), the largest difference
from Octave over the other rows of handyman's ``evaluate`` and, for the ``trapezoid`` cases,
of a trapezoid-rule centroid of handyman's aggregated set (what Octave 0.4.6 computes).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from handyman.core.fuzzy import FIS, load_fis

HERE = Path(__file__).resolve().parent


def trapezoid_centroid(fis: FIS, X: np.ndarray) -> np.ndarray:
    """trapz(y, y*A) / trapz(y, A) of handyman's aggregated sets: (n_rows, n_outputs)."""
    out = np.empty((X.shape[0], len(fis.outputs)))
    for n, x in enumerate(X):
        e = fis.explain(x)
        for o, (y, A) in enumerate(zip(e.grids, e.aggregated, strict=True)):
            dy = np.diff(y)
            out[n, o] = np.sum(dy * (y[1:] * A[1:] + y[:-1] * A[:-1]) / 2) / np.sum(
                dy * (A[1:] + A[:-1]) / 2
            )
    return out


def main() -> None:
    for case in json.loads((HERE / "manifest.json").read_text())["cases"]:
        name = case["name"]
        fis = load_fis(HERE / f"{name}.fis")
        X = np.loadtxt(HERE / f"{name}_inputs.csv", delimiter=",", skiprows=1, ndmin=2)
        Y = np.loadtxt(HERE / f"{name}_octave.csv", delimiter=",", skiprows=1, ndmin=2)
        fired = np.isfinite(Y)
        direct = np.abs(fis.evaluate(X, on_no_rule="ignore") - Y)[fired].max()
        line = f"{name:18} no-fire rows {int((~fired).sum()):3}  evaluate {direct:8.2g}"
        if case["compare"] == "trapezoid":
            trap = np.abs(trapezoid_centroid(fis, X) - Y)[fired].max()
            line += f"  trapezoid centroid {trap:.2g}"
        print(line)


if __name__ == "__main__":
    main()
