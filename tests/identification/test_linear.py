"""The numpy fits the identification calls directly: the same numbers as their estimators."""

import numpy as np
import pytest
from sklearn.model_selection import LeaveOneGroupOut

from shipid.identification import fit_equation, make_estimator
from shipid.identification.search import leave_one_group_out
from shipid.terms import EQUATIONS
from support import training_problem


@pytest.mark.parametrize(
    ("method", "C", "epsilon"),
    [("svr", 1e8, 0.0), ("svr", 1e3, 1e-7), ("ols", 1e8, 0.0), ("lad", 1e8, 0.0)],
)
def test_direct_fit_equals_the_estimators_bit_for_bit(method, C, epsilon):
    problem = training_problem()
    for equation in EQUATIONS:
        X, y = problem.features[equation], problem.targets[equation]
        direct = fit_equation(method, X, y, C, epsilon)
        estimator = make_estimator(method, C, epsilon).fit(X, y)
        np.testing.assert_array_equal(direct.coef, estimator.coef_)
        assert direct.intercept == estimator.intercept_ == 0.0
        np.testing.assert_array_equal(direct.predict(X), estimator.predict(X))
        same = {k: v for k, v in direct.info.items() if k != "fit_time_s"}
        assert same == {k: v for k, v in estimator.fit_info_.items() if k != "fit_time_s"}


def test_other_methods_go_through_their_estimator():
    problem = training_problem()
    X, y = problem.features["N"], problem.targets["N"]
    direct = fit_equation("ridge", X, y)
    np.testing.assert_array_equal(direct.coef, make_estimator("ridge").fit(X, y).coef_)
    assert "alpha" in direct.info


def test_leave_one_group_out_splits_as_scikit_learn():
    groups = np.array([2, 2, 0, 1, 1, 1, 0, 2])
    ours = leave_one_group_out(groups)
    theirs = list(LeaveOneGroupOut().split(np.zeros((8, 1)), groups=groups))
    assert len(ours) == len(theirs) == 3
    for (train, test), (train_ref, test_ref) in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(train, train_ref)
        np.testing.assert_array_equal(test, test_ref)
