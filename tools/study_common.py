"""What the study scripts share (tools/study-selectors-summary, tools/study-active-learning,
tools/study-realistic-selectors, tools/study-thesis-selectors): mean ± SEM over repetitions
and the sample efficiency against Random.

Sample efficiency of a method at N poses = N / (the pose count at which the method's mean
error equals Random's mean error at N), the crossing interpolated linearly in log error
over log poses between the counts of the schedule.
"""
import csv
import math


def stats(values):
    """Mean and standard error of the mean (0 for a single value)."""
    m = sum(values) / len(values)
    if len(values) < 2:
        return m, 0.0
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1) / len(values))


def poses_to_reach(curve, target):
    """Where a curve n -> error first reaches target, log-log interpolated; the first count
    when the curve starts at or below target; None if it never does within the schedule."""
    pts = sorted(curve.items())
    if pts and pts[0][1] <= target:
        return pts[0][0]
    for (n0, e0), (n1, e1) in zip(pts, pts[1:]):
        if e0 >= target >= e1:
            if e0 == e1:
                return n0
            t = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(n0) + t * (math.log(n1) - math.log(n0)))
    return None


def efficiency(curve, random_curve, n):
    """(poses at which curve reaches random_curve[n], N / those poses); None, None if never."""
    at = poses_to_reach(curve, random_curve[n])
    return (at, n / at) if at else (None, None)


def difference_in_sems(mean_a, sem_a, mean_b, sem_b):
    """(mean_a - mean_b) in units of the standard error of the difference."""
    s = math.sqrt(sem_a ** 2 + sem_b ** 2)
    return (mean_a - mean_b) / s if s > 0 else 0.0


def read_errors(paths):
    """n_train -> [(position_mm, geodesic_deg, iteration), ...] over the rows of alcal calibrate
    result files (one entry per repetition and iteration)."""
    by_n = {}
    for path in paths:
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                n = int(r["n_train"])
                if n > 0:
                    by_n.setdefault(n, []).append(
                        (float(r["position_mm"]), float(r["geodesic_deg"]), int(r["iteration"])))
    return by_n


def write_csv(path, rows, fields=None):
    """Rows (dicts) to a CSV, floats to 6 significant digits."""
    fields = fields or (list(rows[0].keys()) if rows else [])
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
