"""The search's checkpoint: a small JSON record that, with the store, rebuilds the algorithm.

Nothing in an output folder is ever loaded as code. The checkpoint holds data
only: the search it belongs to (the study's name in the store, its algorithm,
population size and seed), the complete generations, pymoo's evaluation count,
the stall count and the designs simulated for the study at that point, the
state of the algorithm's random generator (``bit_generator.state``: plain
integers) and the current population as its members' design codes (1-based)
with the attributes pymoo's survival gave them (``rank``, ``crowding``, and
the generation each was born in). The members' objectives and violations are
taken from the store, so a checkpoint cannot bring scores of its own.

The search writes it atomically before its first generation and after every
complete one, so a run killed in its first generation resumes from the seed.
A checkpoint that is not valid JSON, is larger than :data:`MAX_BYTES`, is of
another search, or fails any check (a count that is not a whole number, a code
out of range, a member the study never evaluated, an attribute pymoo's
survival does not set, a random state the generator refuses) is ignored with
a one-line warning on stderr naming the file, and the search warm-starts from
the store. An old ``checkpoint.pkl`` is never unpickled, only reported.

Restoring sets what pymoo 0.6.2's NSGA-II and SMS-EMOA read in their next
generation: the population in order with X, F, G and the survival's
attributes, the random generator, the generation and evaluation counters. The
continuation is then the uninterrupted run's, design for design (the study
tests compare the evaluation order of a resumed and an uninterrupted run for
both algorithms).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymoo.core.population import Population

from acausal.files import write_atomically
from acausal.optimise.problem import evaluated_population

__all__ = ["CHECKPOINT", "OLD_CHECKPOINT", "Checkpoint", "SavedSearch"]

CHECKPOINT = "checkpoint.json"
#: The pickle earlier versions wrote: reported, never loaded.
OLD_CHECKPOINT = "checkpoint.pkl"
FORMAT = "acausal optimiser checkpoint"
VERSION = 1
#: A checkpoint above this size is not read (a population of thousands is well below) [bytes].
MAX_BYTES = 16 * 2**20
#: The individual attributes pymoo's survival sets and the next generation's mating reads.
MEMBER_ATTRIBUTES = ("rank", "crowding", "n_gen", "n_iter")
COUNTS = ("generations", "evaluations", "stalled", "simulated")


class InvalidCheckpoint(Exception):
    """Why a checkpoint cannot be used (the message completes "the checkpoint ...")."""


@dataclass(frozen=True)
class SavedSearch:
    """A search as its checkpoint saved it, checked against the study and the store.

    Attributes
    ----------
    generations:
        Complete generations; 0 for a search saved before its first.
    evaluations:
        pymoo's evaluation count.
    stalled:
        Generations in a row that simulated nothing new.
    simulated:
        Designs simulated for the study when the checkpoint was written.
    random_state:
        The algorithm's ``bit_generator.state``.
    population:
        The current population with the store's objectives; before the first
        generation, the warm start's first population, or ``None``.
    """

    generations: int
    evaluations: int
    stalled: int
    simulated: int
    random_state: dict
    population: Population | None

    def restore(self, algorithm) -> None:
        """Set ``algorithm`` (new, set up, its first population :attr:`population` if 0 generations) to this state."""
        algorithm.random_state.bit_generator.state = self.random_state
        algorithm.evaluator.n_eval = self.evaluations
        if self.generations:
            algorithm.pop = self.population
            algorithm.n_gen = self.generations + 1
            algorithm.is_initialized = True
            algorithm.start_time = time.time()
            algorithm._set_optimum()


class Checkpoint:
    """The checkpoint file of one study's search.

    Parameters
    ----------
    path:
        The file (``<out>/checkpoint.json``).
    study:
        The study.
    study_id:
        The study's name in the store.
    """

    def __init__(self, path: str | os.PathLike, study, study_id: str):
        self.path, self.study, self.study_id = Path(path), study, study_id
        self._unwritable = False

    def save(self, algorithm, stalled: int, simulated: int) -> None:
        """Write the algorithm's state after its last complete generation, atomically.

        A checkpoint that cannot be written (the disk filled) is reported once
        on stderr and the search goes on: the store keeps every evaluation, and
        a resume replays from the last checkpoint written, or warm-starts.
        """
        if algorithm.is_initialized:
            generations, members = algorithm.n_gen - 1, algorithm.pop
        else:  # before the first generation: a warm start's first population, if any
            sampling = algorithm.initialization.sampling
            generations, members = 0, sampling if isinstance(sampling, Population) else []
        record = {
            "format": FORMAT,
            "version": VERSION,
            **self._identity(),
            "generations": generations,
            "evaluations": int(algorithm.evaluator.n_eval),
            "stalled": stalled,
            "simulated": simulated,
            "random_state": algorithm.random_state.bit_generator.state,
            "members": [_member(individual) for individual in members],
        }
        try:
            # Crowding distances may be infinite: Python's JSON writes and reads them as Infinity.
            write_atomically(self.path, json.dumps(record, separators=(",", ":")))
        except OSError as error:
            if not self._unwritable:
                _warn(self.path, f"cannot be written ({error.strerror or error}); searching on")
            self._unwritable = True

    def load(self, stored) -> SavedSearch | None:
        """The saved search, or ``None`` if there is none usable (a warning on stderr says why).

        Parameters
        ----------
        stored:
            The study's evaluations in the store.
        """
        old = self.path.with_name(OLD_CHECKPOINT)
        if old.exists():
            _warn(old, "is a pickle of an earlier acausal version and is never loaded; delete it")
        if not self.path.exists():
            return None
        try:
            record = _read(self.path)
            self._check(record)
            members = record["members"]
            population = _population(members, self.study, stored) if members else None
            _check_random_state(record["random_state"])
        except InvalidCheckpoint as error:
            _warn(self.path, f"is ignored: {error}; resuming from the study's stored evaluations")
            return None
        return SavedSearch(
            *(record[name] for name in COUNTS),
            record["random_state"],
            population,
        )

    def _identity(self) -> dict:
        """What names the search a checkpoint belongs to."""
        study = self.study
        return {
            "study": self.study_id,
            "algorithm": study.algorithm,
            "population": study.population,
            "seed": study.seed,
        }

    def _check(self, record: dict) -> None:
        for name, value in self._identity().items():
            if record.get(name) != value:
                raise InvalidCheckpoint(f"is of another study or search ({name} differs)")
        for name in COUNTS:
            if not _is_count(record.get(name)):
                raise InvalidCheckpoint(f"has no valid '{name}'")
        if not isinstance(record.get("members"), list):
            raise InvalidCheckpoint("has no list of members")
        if record["generations"] and not record["members"]:
            raise InvalidCheckpoint("has no members after a generation")


def _member(individual) -> dict:
    attributes = {
        name: _plain(individual.data[name]) for name in MEMBER_ATTRIBUTES if name in individual.data
    }
    return {"codes": [int(code) + 1 for code in individual.X], "attributes": attributes}


def _plain(value):
    """A numpy scalar as the Python number JSON writes."""
    return value.item() if hasattr(value, "item") else value


def _read(path: Path) -> dict:
    try:
        if path.stat().st_size > MAX_BYTES:
            raise InvalidCheckpoint(f"is larger than {MAX_BYTES // 2**20} MB")
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as error:
        raise InvalidCheckpoint(f"cannot be read ({type(error).__name__})") from None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise InvalidCheckpoint("is not an acausal optimiser checkpoint")
    if record.get("version") != VERSION:
        raise InvalidCheckpoint(f"has another version (this acausal reads {VERSION})")
    return record


def _population(members: list, study, stored) -> Population:
    """The population of ``members`` with the store's objectives, in the saved order."""
    by_codes = {evaluation.codes: evaluation for evaluation in stored}
    evaluations, attributes = [], []
    for member in members:
        if not isinstance(member, dict) or not isinstance(member.get("attributes"), dict):
            raise InvalidCheckpoint("has a member that is not {codes, attributes}")
        design = _codes(member.get("codes"), study.levels)
        if design not in by_codes:
            raise InvalidCheckpoint(f"has a member {list(design)} the study never evaluated")
        saved = member["attributes"]
        if not set(saved) <= set(MEMBER_ATTRIBUTES) or not all(map(_is_number, saved.values())):
            raise InvalidCheckpoint(f"has a member {list(design)} with invalid attributes")
        evaluations.append(by_codes[design])
        attributes.append(saved)
    population = evaluated_population(evaluations, study.objectives)
    for individual, saved in zip(population, attributes, strict=True):
        individual.data.update(saved)
    return population


def _codes(value, levels) -> tuple[int, ...]:
    if (
        not isinstance(value, list)
        or len(value) != len(levels)
        or not all(
            _is_count(code) and 1 <= code <= level
            for code, level in zip(value, levels, strict=True)
        )
    ):
        raise InvalidCheckpoint("has a member whose codes are not a design's")
    return tuple(value)


def _check_random_state(state) -> None:
    # The generator pymoo makes (default_rng) checks the state when it is set.
    try:
        np.random.default_rng().bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError):
        raise InvalidCheckpoint("has a random state the generator refuses") from None


def _is_count(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_number(value) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and not (isinstance(value, float) and math.isnan(value))
    )


def _warn(path: Path, message: str) -> None:
    print(f"{path}: warning: the checkpoint {message}", file=sys.stderr)
