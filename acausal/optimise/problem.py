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
from pymoo.algorithms.moo import sms
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.rounding import RoundingRepair
from pymoo.operators.sampling.rnd import IntegerRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection

__all__ = ["DesignProblem", "make_algorithm", "evaluated_population"]

ALGORITHM_CLASSES = {"nsga2": NSGA2, "sms-emoa": sms.SMSEMOA}


class DesignProblem(Problem):
    """Minimise ``objective_count`` objectives over integer codes with ``levels`` values each.

    Parameters
    ----------
    levels:
        The number of values of each design variable.
    objective_count:
        The number of objectives.
    evaluator:
        The batch evaluator (see the module); reattached after unpickling, since
        it may hold worker processes.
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

    def __getstate__(self):
        state = dict(self.__dict__)
        state["evaluator"] = None
        return state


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
    options = {}
    if name == "sms-emoa":
        options["selection"] = TournamentSelection(func_comp=_cv_and_dom_tournament)
    return ALGORITHM_CLASSES[name](
        **options,
        pop_size=population,
        sampling=IntegerRandomSampling() if sampling is None else sampling,
        crossover=SBX(prob=0.9, eta=15, vtype=float, repair=RoundingRepair()),
        mutation=PM(eta=20, vtype=float, repair=RoundingRepair()),
        eliminate_duplicates=True,
    )


def _cv_and_dom_tournament(*arguments, **options):
    """SMS-EMOA's tournament, by a name pickle can find (pymoo's decorator hides the original's)."""
    return sms.cv_and_dom_tournament(*arguments, **options)


def evaluated_population(codes, objectives, violations) -> Population:
    """A population of designs already evaluated (1-based codes), which pymoo will not evaluate again."""
    population = Population.new(
        "X",
        np.asarray(codes, dtype=float) - 1.0,
        "F",
        np.asarray(objectives, dtype=float),
        "G",
        np.asarray(violations, dtype=float),
    )
    for individual in population:
        individual.evaluated = {"F", "G", "H", "CV", "feas"}
    return population
