"""The paper's experiment from Python: the three runs of the README's
table (law (6) and law (9) without feedback, law (9) with haptic
feedback), the table printed in Markdown (mm, N) and one figure, the
followers' position error over time, written with matplotlib.

    pip install ./bindings/python matplotlib
    python bindings/python/examples/paper.py [OUT.png]

The scenario is hitl-sim's PaperScenario.paper (its docs list every
parameter): 20 s at 1 kHz; the series are kept at 100 Hz for the plot.
"""

import sys

import numpy as np

import hitl_formation as hf

RUNS = [
    ("law (6), no feedback", "gradient", False),
    ("law (9), no feedback", "modified", False),
    ("law (9) + haptic feedback", "modified", True),
]

COLUMNS = [
    ("0–5 s RMS (mm)", "first_rms", 1e3),
    ("0–5 s peak (mm)", "first_peak", 1e3),
    ("5–20 s RMS (mm)", "later_rms", 1e3),
    ("5–20 s peak (mm)", "later_peak", 1e3),
    ("shape 0–5 s RMS (mm)", "shape_first_rms", 1e3),
    ("peak distance error (mm)", "distance_peak", 1e3),
    ("force RMS (N)", "force_rms", 1.0),
    ("force peak (N)", "force_peak", 1.0),
]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "paper_error.png"
    results = [(title, *hf.run_paper(law, feedback, every=10)) for title, law, feedback in RUNS]

    print("| run | " + " | ".join(c[0] for c in COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 1) + "|")
    for title, _, table in results:
        cells = [f"{table[key] * scale:.3f}" if scale == 1.0 else f"{table[key] * scale:.2f}" for _, key, scale in COLUMNS]
        print(f"| {title} | " + " | ".join(cells) + " |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for (title, series, _), colour in zip(results, ["tab:red", "tab:blue", "tab:green"]):
        # The worse of the two followers at each instant (mm).
        err = np.linalg.norm(series["error"], axis=-1).max(axis=-1) * 1e3
        ax.plot(series["t"], err, color=colour, label=title, linewidth=1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("follower position error (mm)")
    ax.set_title("Followers' error against the shape placed at the leader")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"figure written to {out}")


if __name__ == "__main__":
    main()
