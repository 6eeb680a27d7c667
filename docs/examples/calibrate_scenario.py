#!/usr/bin/env python3
"""Calibrates a scenario robot from Python and plots the test error against the measured poses.

    PYTHONPATH=build/python /usr/bin/python3 docs/examples/calibrate_scenario.py \
        --scenario data/scenarios/compliant.toml --out error.png

Runs the same engine as `alcal calibrate` for two selectors, prints one table row per
iteration and, when matplotlib is installed, writes the figure to --out.
"""

import argparse
import sys

import alcal


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="data/scenarios/geometric.toml")
    p.add_argument("--methods", default="random,gsx", help="comma-separated selector names")
    p.add_argument("--batch", type=int, default=25)
    p.add_argument("--iterations", type=int, default=4)
    p.add_argument("--quick", action="store_true", help="tiny pool and training (a smoke test, not a study)")
    p.add_argument("--out", default="calibration_error.png")
    args = p.parse_args()

    settings = dict(scenario=args.scenario, batch=args.batch, iterations=args.iterations, seed=1)
    if args.quick:
        settings.update(pool_size=200, pretrain_samples=100, pretrain_epochs=1, train_epochs=1)
    curves = {}
    for method in args.methods.split(","):
        records = alcal.calibrate(settings, method=method, as_frame=False,
                                  progress=lambda s: print(f"\r{method}: iteration {s['iteration']} {s['stage']:8}",
                                                           end="", file=sys.stderr))
        print(file=sys.stderr)
        curves[method] = (records["n_train"], records["position_mm"])
        for n, e in zip(*curves[method]):
            print(f"{method:12} {n:6d} poses  {e:9.3f} mm")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for method, (n, e) in curves.items():
        ax.plot(n, e, marker="o", label=method)
    ax.set_xlabel("measured poses")
    ax.set_ylabel("mean position error on the test set [mm]")
    ax.set_yscale("log")
    ax.set_title(alcal.Scenario.from_file(args.scenario).name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
