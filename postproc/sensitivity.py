"""Global sensitivity of a surrogate: Sobol first- and total-order indices (SALib, Saltelli/Jansen).

S1 is the share of the response variance over the uniform factor box explained by a factor alone,
ST that including all its interactions; both dimensionless, with bootstrap confidence half-widths.
"""
import pandas as pd
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample


def sobol_indices(func, bounds, n=1024, seed=0, conf_level=0.95, num_resamples=100):
    """Sobol indices of func over the box bounds ({factor: (lo, hi)}, uniform factors).

    func: callable taking a DataFrame with one column per factor and returning the (m,) response,
    e.g. a surrogate's predict. n: base sample size, a power of 2 (n * (d + 2) evaluations);
    seed seeds the scrambled Sobol sequence and the bootstrap. Returns a DataFrame with columns
    factor, S1, S1_conf, ST, ST_conf (conf: half-width of the conf_level interval)."""
    factors = list(bounds)
    problem = {"num_vars": len(factors), "names": factors, "bounds": [list(bounds[f]) for f in factors]}
    X = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    y = func(pd.DataFrame(X, columns=factors))
    res = sobol_analyze.analyze(problem, y, calc_second_order=False, num_resamples=num_resamples,
                                conf_level=conf_level, seed=seed)
    return pd.DataFrame({"factor": factors, "S1": res["S1"], "S1_conf": res["S1_conf"],
                         "ST": res["ST"], "ST_conf": res["ST_conf"]})
