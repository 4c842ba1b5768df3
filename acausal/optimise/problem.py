"""The search as pymoo sees it: integer codes in, objectives and a constraint violation out.

pymoo works on 0-based codes ``0 … levels − 1`` (its bounds); everything outside
this module speaks the design space's 1-based codes. The problem knows nothing
about dampers: it hands each batch of designs to an evaluator, a callable
``(codes: n × d int array, 1-based) -> (F: n × m, G: n × 1)``, with ``G > 0``
for a design that failed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.moo.sms import SMSEMOA
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.rounding import RoundingRepair
from pymoo.operators.sampling.rnd import IntegerRandomSampling

__all__ = ["DesignProblem", "evaluated_population", "make_algorithm", "objective_matrix"]

ALGORITHM_CLASSES = {"nsga2": NSGA2, "sms-emoa": SMSEMOA}
#: The objectives pymoo sees for a failed design: any finite value, since its violation
#: ranks it behind every feasible design; finite keeps pymoo's arithmetic clean.
FAILED_OBJECTIVE = 1.0e9


class DesignProblem(Problem):
    """Minimise ``objective_count`` objectives over integer codes with ``levels`` values each.

    Parameters
    ----------
    levels:
        The number of values of each design variable.
    objective_count:
        The number of objectives.
    evaluator:
        The batch evaluator (see the module).
    """

    def __init__(self, levels: Sequence[int], objective_count: int, evaluator=None):
        levels = np.asarray(levels, dtype=int)
        super().__init__(
            n_var=len(levels),
            n_obj=objective_count,
            n_ieq_constr=1,
            xl=np.zeros(len(levels)),
            xu=levels - 1.0,
            vtype=int,
        )
        self.evaluator = evaluator

    def _evaluate(self, X, out, *args, **kwargs):
        # The operators repair to whole numbers but keep a float array.
        codes = np.rint(X).astype(int) + 1
        out["F"], out["G"] = self.evaluator(codes)


def make_algorithm(name: str, population: int, sampling=None):
    """NSGA-II or SMS-EMOA with integer operators and duplicate elimination.

    Parameters
    ----------
    name:
        ``"nsga2"`` or ``"sms-emoa"``.
    population:
        The population size.
    sampling:
        The first population: ``None`` for random integer codes, or an evaluated
        :class:`~pymoo.core.population.Population` (a warm start).
    """
    return ALGORITHM_CLASSES[name](
        pop_size=population,
        sampling=IntegerRandomSampling() if sampling is None else sampling,
        crossover=SBX(prob=0.9, eta=15, vtype=float, repair=RoundingRepair()),
        mutation=PM(eta=20, vtype=float, repair=RoundingRepair()),
        eliminate_duplicates=True,
    )


def objective_matrix(evaluations, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(F, G)`` of stored evaluations as pymoo wants them: objectives, and a violation of 1 for a failed design."""
    F = np.array(
        [
            [e.objectives[name] for name in names]
            if e.status == "ok"
            else [FAILED_OBJECTIVE] * len(names)
            for e in evaluations
        ],
        dtype=float,
    ).reshape(len(evaluations), len(names))
    G = np.array([[0.0 if e.status == "ok" else 1.0] for e in evaluations]).reshape(-1, 1)
    return F, G


def evaluated_population(evaluations, names: Sequence[str]) -> Population:
    """A population of stored evaluations (objectives ``names``), which pymoo will not evaluate again.

    X holds the 0-based codes as integers, as pymoo's integer sampling and
    rounding repair leave them.
    """
    F, G = objective_matrix(evaluations, names)
    population = Population.new(
        "X", np.array([e.codes for e in evaluations], dtype=int).reshape(len(evaluations), -1) - 1,
        "F", F,
        "G", G,
    )  # fmt: skip
    for individual in population:
        individual.evaluated = {"F", "G", "H", "CV", "feas"}
    return population
