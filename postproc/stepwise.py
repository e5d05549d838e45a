"""Stepwise OLS meta-model of one DOE response (JMP-style mixed stepwise with effect heredity).

Factors are coded to [-1, 1] from their bounds (lo -> -1, hi -> +1) before terms are built, so
main effects and interactions are not collinear and coefficients are in coded units: a main-effect
coefficient is half the change of the response across that factor's range.
"""
import math
from dataclasses import asdict, dataclass

import numpy as np
import statsmodels.api as sm

INTERCEPT = "Intercept"


def candidate_terms(factors):
    """Main effects, then every two-way interaction "a:b", in the given factor order."""
    factors = list(factors)
    bad = [f for f in factors if ":" in f]
    if bad:
        raise ValueError(f"factor names may not contain ':' (reserved for interactions): {bad}")
    return factors + [f"{a}:{b}" for i, a in enumerate(factors) for b in factors[i + 1:]]


def _parents(term):
    return term.split(":")


def _columns(data, names):
    """{name: 1-D float array} from a DataFrame or mapping; ValueError naming a bad column."""
    out = {}
    for name in names:
        if name not in data:
            raise ValueError(f"column {name!r} is missing")
        try:
            col = np.atleast_1d(np.asarray(data[name], dtype=float))
        except (TypeError, ValueError):
            raise ValueError(f"column {name!r} is not numeric") from None
        if np.isnan(col).any():
            raise ValueError(f"column {name!r} contains NaN")
        out[name] = col
    return out


def _bounds(cols, bounds):
    """Validated {factor: (lo, hi)}; default the data range."""
    out = {}
    for f, x in cols.items():
        if bounds is not None and f not in bounds:
            raise ValueError(f"no bounds given for factor {f!r}")
        lo, hi = (x.min(), x.max()) if bounds is None else bounds[f]
        if not lo < hi:
            raise ValueError(f"factor {f!r} needs bounds lo < hi, got ({lo}, {hi})")
        out[f] = (float(lo), float(hi))
    return out


def _code(cols, bounds):
    """Raw factor values -> coded [-1, 1] units."""
    return {f: (2.0 * x - bounds[f][0] - bounds[f][1]) / (bounds[f][1] - bounds[f][0]) for f, x in cols.items()}


def _design(coded, terms):
    """Model matrix: a column of ones, then one column per term (product of its coded factors)."""
    n = len(next(iter(coded.values())))
    return np.column_stack([np.ones(n)] + [np.prod([coded[f] for f in _parents(t)], axis=0) for t in terms])


def _ols(coded, y, terms):
    """statsmodels OLS fit of y on terms, or None if the design is rank-deficient or leaves no residual df."""
    X = _design(coded, terms)
    if X.shape[0] <= X.shape[1] or np.linalg.matrix_rank(X) < X.shape[1]:
        return None
    return sm.OLS(y, X).fit()


def _best_entry(coded, y, terms, candidates):
    """(term, p) of the eligible candidate with the smallest p-value, or None.

    Heredity: an interaction is eligible only when both its factors are in the model."""
    best = None
    for t in candidates:
        if t in terms or (":" in t and not all(f in terms for f in _parents(t))):
            continue
        res = _ols(coded, y, terms + [t])
        p = math.nan if res is None else res.pvalues[-1]
        if np.isfinite(p) and (best is None or p < best[1]):
            best = (t, p)
    return best


def _worst_leaver(coded, y, terms):
    """(term, p) of the removable term with the largest p-value, or None.

    Heredity: a main effect is removable only while no interaction containing it is in the model."""
    res = _ols(coded, y, terms) if terms else None
    if res is None:
        return None
    pvals = dict(zip(terms, res.pvalues[1:]))
    removable = [t for t in terms if np.isfinite(pvals[t]) and not any(t != u and t in _parents(u) for u in terms)]
    return max(((t, pvals[t]) for t in removable), key=lambda tp: tp[1], default=None)


def _select(coded, y, factors, p_enter, p_leave, max_steps):
    """Mixed stepwise: per step one forward entry (p < p_enter) then one backward removal (p > p_leave).

    Stops when a step changes nothing, when it returns to a model already visited (a cycle), or
    after max_steps steps. Returns the selected terms in entry order."""
    candidates = candidate_terms(factors)
    terms, seen = [], {frozenset()}
    for _ in range(max_steps):
        before = list(terms)
        entry = _best_entry(coded, y, terms, candidates)
        if entry is not None and entry[1] < p_enter:
            terms.append(entry[0])
        leaver = _worst_leaver(coded, y, terms)
        if leaver is not None and leaver[1] > p_leave:
            terms.remove(leaver[0])
        if terms == before or frozenset(terms) in seen:
            break
        seen.add(frozenset(terms))
    return terms


def _subset(coded, idx):
    return {f: x[idx] for f, x in coded.items()}


def _cv_rmse(coded, y, select_args, folds, seed):
    """k-fold CV RMSE (response units): the whole selection is re-run on each training part.

    Folds: a numpy Generator(seed) permutation of the rows split into min(folds, n) near-equal
    parts. nan if some training part is too small to fit."""
    n = len(y)
    sse = 0.0
    for test in np.array_split(np.random.default_rng(seed).permutation(n), min(folds, n)):
        train = np.setdiff1d(np.arange(n), test)
        terms = _select(_subset(coded, train), y[train], *select_args)
        res = _ols(_subset(coded, train), y[train], terms)
        if res is None:
            return math.nan
        sse += float(np.sum((y[test] - _design(_subset(coded, test), terms) @ res.params) ** 2))
    return math.sqrt(sse / n)


@dataclass
class MetaModel:
    """A fitted stepwise meta-model; `predict` takes raw (uncoded) factor values."""
    response: str
    factors: list
    bounds: dict        # factor -> (lo, hi) in raw units, coded to (-1, +1)
    terms: list         # selected terms in entry order
    coefficients: dict  # "Intercept" and each term, coded units
    pvalues: dict       # t-test p-value of each coefficient in the final model
    r2: float
    adj_r2: float
    rmse: float         # sqrt(SSE / (n - p)), response units (JMP "RMSE")
    cv_rmse: float      # sqrt(mean squared k-fold prediction error), response units; nan if not computed
    n: int

    def predict(self, data):
        """Predicted response at raw factor values (DataFrame or mapping of arrays; all factors needed)."""
        coded = _code(_columns(data, self.factors), self.bounds)
        beta = np.array([self.coefficients[k] for k in [INTERCEPT, *self.terms]])
        return _design(coded, self.terms) @ beta

    def to_dict(self):
        """JSON-safe dict (plain floats, lists, str; nan -> None)."""
        out = asdict(self)
        out["bounds"] = {f: list(b) for f, b in self.bounds.items()}
        out["cv_rmse"] = None if math.isnan(self.cv_rmse) else self.cv_rmse
        return out


def fit_stepwise(df, response, factors, bounds=None, p_enter=0.05, p_leave=0.1, max_steps=100,
                 cv_folds=5, seed=0):
    """Stepwise OLS of df[response] on the factors' main effects and two-way interactions.

    bounds: {factor: (lo, hi)} used for coding (default: data min/max). p_enter/p_leave: thresholds
    on a term's t-test p-value (= partial F, JMP "Prob>F") to enter/leave; p_enter <= p_leave.
    cv_folds: folds for cv_rmse (None skips it); seed: seeds the fold shuffle. With too few rows
    for any term to enter, the model is intercept-only."""
    if not p_enter <= p_leave:
        raise ValueError(f"p_enter ({p_enter}) must not exceed p_leave ({p_leave})")
    factors = list(factors)
    cols = _columns(df, [response, *factors])
    y = cols.pop(response)
    if len(y) < 2:
        raise ValueError(f"need at least 2 rows to fit {response!r}, got {len(y)}")
    bounds = _bounds(cols, bounds)
    coded = _code(cols, bounds)
    select_args = (factors, p_enter, p_leave, max_steps)
    terms = _select(coded, y, *select_args)
    res = _ols(coded, y, terms)
    names = [INTERCEPT, *terms]
    return MetaModel(
        response=response, factors=factors, bounds=bounds, terms=terms,
        coefficients={k: float(v) for k, v in zip(names, res.params)},
        pvalues={k: float(v) for k, v in zip(names, res.pvalues)},
        r2=float(res.rsquared) if terms else 0.0,
        adj_r2=float(res.rsquared_adj) if terms else 0.0,
        rmse=math.sqrt(res.mse_resid), n=len(y),
        cv_rmse=_cv_rmse(coded, y, select_args, cv_folds, seed) if cv_folds else math.nan)
