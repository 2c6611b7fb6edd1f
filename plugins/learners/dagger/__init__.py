"""The ``dagger`` learner: imitation of the task's expert (Ross et al. 2011). Rooms: ``config``, ``imitation``
(the aggregated data set and the fit), ``training`` (one session), ``learner``, ``plugin``. See README.md."""
