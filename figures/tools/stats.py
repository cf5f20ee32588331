"""Mean and 95 % Student-t interval over seeds, shared by the figure scripts. Stdlib only."""
import math
import statistics

# two-sided 95 % Student t quantiles for n - 1 degrees of freedom (1.96 beyond the table)
T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23}


def interval(values):
    """(mean, half-width of the 95 % t-interval) of the numbers; half-width NaN for one value."""
    v = [float(x) for x in values]
    m = statistics.fmean(v)
    if len(v) < 2:
        return m, float("nan")
    return m, T95.get(len(v) - 1, 1.96) * statistics.stdev(v) / math.sqrt(len(v))


def fmt(values):
    """mean ± 95 % half-width of the numbers among values (None/"" skipped), or "–"."""
    v = [float(x) for x in values if x not in (None, "")]
    if not v:
        return "–"
    m, h = interval(v)
    return f"{m:.3g} ± {h:.2g}"
