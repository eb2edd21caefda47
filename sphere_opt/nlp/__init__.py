"""Direct-collocation transcription of a Problem into an NLP (used by ``solvers.collocation``).

One concept per module: ``scheme`` (collocation coefficients), ``layout`` (grid and point
order), ``structure`` (what decides the NLP's shape, the cache key), ``points`` (per-point
functions), ``collocation`` (the NLP), ``bounds`` (bounds of one solve), ``scaling``,
``guess`` (initial guesses), ``solution`` (unscaling, trajectories, replay), ``diagnostics``
(worst-violated constraints by name).
"""
