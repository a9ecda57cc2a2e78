"""The value a problem gives every objective and constraint of an evaluation it could not
compute (a rollout that produced a non-finite number): finite, so every optimiser can rank
it, and worse than any real value. An optimiser that must tell a failed evaluation from a
bad one (the gradient baseline) treats values at or above it as failed. Written here, the
layer both ``problems/`` and ``algorithms/`` may import."""

NONFINITE_PENALTY = 1e20
