"""Coverage and width of each interval method on simulated studies of the study's shape.

Per scenario (topgrasp.calibration.SCENARIOS: with and without a training-objects effect,
a true difference of zero and not) and interval method: how often the 95% interval covers
the true difference, beside the nominal, and its mean width. 4 groups × 40 objects, 3 folds,
R partitions (split.repeats) for the methods that use them.

    python benchmarks/bench_calibration.py [--studies 250] [--repeats 5]

Target: the headline method (calibration.HEADLINE) within Monte Carlo error of the nominal
in every scenario (at least 0.93, the bound tests/test_calibration.py holds)."""

import argparse

from topgrasp import calibration


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--studies", type=int, default=250, help="simulated studies a scenario")
    parser.add_argument("--repeats", type=int, default=5, help="partitions R")
    parser.add_argument("--confidence", type=float, default=0.95)
    args = parser.parse_args()
    counted = args.studies * 4
    error = calibration.monte_carlo_error(args.confidence, counted)
    print(f"{counted} intervals a scenario (4 groups × {args.studies} studies), 40 objects a "
          f"group, 3 folds, R = {args.repeats}; nominal {args.confidence:.2f}, Monte Carlo SE "
          f"of a coverage ±{error:.3f}; headline: {calibration.HEADLINE}\n")
    print("| scenario | method | coverage | nominal | width |\n|---|---|---|---|---|")
    for scenario in calibration.SCENARIOS:
        found = calibration.coverage(scenario, studies=args.studies, repeats=args.repeats,
                                     confidence=args.confidence)
        for method, (rate, width) in found.items():
            mark = " **(headline)**" if method == calibration.HEADLINE else ""
            print(f"| {scenario.name} | {method}{mark} | {rate:.3f} | {args.confidence:.2f} "
                  f"| {width:.3f} |", flush=True)


if __name__ == "__main__":
    main()
