"""Array-native implementations of pymoo's optimisers: the same operators, the same survival
and the same random draws as pymoo's own classes (their runs are equal for the same seed;
tested against pymoo's flow, which stays the reference), computed on arrays instead of
``Population``/``Individual`` objects."""
