"""The linear algebra layer: the generalized eigensolver and the factorizations it solves with.

:mod:`~descriptors.linalg.eigen` is the facade (``eigensolve``): a dense path, the block
Krylov–Schur method (:mod:`~descriptors.linalg.krylov`, on the tall-block kernels of
:mod:`~descriptors.linalg.blocks`) and the ARPACK path (:mod:`~descriptors.linalg.arpack`),
their residuals and polishing (:mod:`~descriptors.linalg.residuals`) and what they return
(:mod:`~descriptors.linalg.result`). :mod:`~descriptors.linalg.factorization` is the one
interface to the sparse factorizations and chooses among their backends, one module each
(:mod:`~descriptors.linalg.cholmod` on :mod:`~descriptors.linalg.cholmod_library` and
:mod:`~descriptors.linalg.metis`, :mod:`~descriptors.linalg.cholespy_solver`,
:mod:`~descriptors.linalg.superlu`); complex Hermitian problems go through
:mod:`~descriptors.linalg.hermitian`. :mod:`~descriptors.linalg.runtime` holds the
process-wide tuning that only an explicit call applies, :mod:`~descriptors.linalg.pages` the
workspace allocation. A new factorization is one new backend module and its place in
the choice in ``factorization``.
"""
