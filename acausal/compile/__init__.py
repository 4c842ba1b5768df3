"""The compiler: a parsed Assembly in, a generated module of numba functions and its metadata out.

:func:`compile_assembly` compiles (or loads from the cache); :func:`check_part`
reports on a part without compiling numba code. The passes and their order are
in :mod:`acausal.compile.pipeline`.
"""

from acausal.compile.pipeline import GeneratedModule, check_part, compile_assembly

__all__ = ["GeneratedModule", "check_part", "compile_assembly"]
