# The reference for tests/check/two_sample_test_test.cpp: scikit-learn's L2-penalised logistic
# regression on standardised data, and its AUC. Writes logistic_l2_reference.txt:
#   /usr/bin/python3 tests/data/analysis/logistic_l2.py > tests/data/analysis/logistic_l2_reference.txt
# (Debian 12: python3-sklearn 1.2.1, numpy 1.24.2.) newton-cg warns that it did not reach tol: it
# stops at machine precision; scipy.optimize.minimize(BFGS) on the same penalised log-likelihood
# agrees to 1e-8.
import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import roc_auc_score
from sklearn.preprocessing import StandardScaler


def vec(v):
    return "{ " + ", ".join(repr(float(x)) for x in v) + " }"


def block(title, x, y, C, commands):
    z = StandardScaler().fit_transform(x)
    fit = LogisticRegression(C=C, penalty="l2", solver="newton-cg", tol=1e-10, max_iter=10000)
    fit.fit(z, y)
    print("// ---- " + title)
    for j in range(x.shape[1]):
        print("x%d: %s" % (j + 1, vec(x[:, j])))
    print("y: " + vec(y))
    for c in commands:
        print("// " + c)
    print("C: %r" % C)
    print("intercept: %r" % float(fit.intercept_[0]))
    print("coefficients: " + vec(fit.coef_[0]))
    print("// roc_auc_score(y, fit.decision_function(z))")
    print("auc: %r" % float(roc_auc_score(y, fit.decision_function(z))))


commands = [
    "z = StandardScaler().fit_transform(x)",
    "fit = LogisticRegression(C=C, penalty='l2', solver='newton-cg', tol=1e-10, max_iter=10000).fit(z, y)",
    "intercept: fit.intercept_[0]; coefficients: fit.coef_[0]",
]
rng = np.random.default_rng(7)
# Overlapping groups: 40 samples, 3 features of different scales, one of them uninformative.
x = np.column_stack([rng.normal(0, 1, 40), rng.normal(5, 3, 40), rng.normal(-2, 0.1, 40)])
eta = 1.2 * (x[:, 0]) - 0.4 * (x[:, 1] - 5) / 3
y = (rng.uniform(size=40) < 1 / (1 + np.exp(-eta))).astype(float)
block("overlapping", np.round(x, 6), y, 1.0, commands)
# Perfectly separable groups (as Gen against Orig can be): the penalty keeps the fit finite.
x = np.column_stack([np.r_[rng.normal(0, 1, 12), rng.normal(3, 1, 12)], rng.normal(0, 1, 24)])
x[:12, 0] = np.minimum(x[:12, 0], 1.4)
x[12:, 0] = np.maximum(x[12:, 0], 1.6)
y = np.r_[np.zeros(12), np.ones(12)]
block("separable", np.round(x, 6), y, 0.5, commands)
# AUC with ties: roc_auc_score(labels, scores)
scores = np.array([0.1, 0.4, 0.4, 0.35, 0.8, 0.4, 0.9, 0.1, 0.65, 0.4])
labels = np.array([0, 0, 1, 1, 1, 0, 1, 0, 1, 1])
print("// ---- ties")
print("// roc_auc_score(labels, scores)")
print("scores: " + vec(scores))
print("labels: " + vec(labels))
print("auc: %r" % float(roc_auc_score(labels, scores)))
