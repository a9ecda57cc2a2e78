"""The solutions a front can be asked for, as names (light: the command line offers them)."""

#: the knee (closest to the ideal point after normalisation) or the minimum of one objective
#: (the paper's S2, S3 are min-f2, min-f3): :func:`benchmark.analysis.selection.pick_solution`
PICKS = ("knee", "min-f1", "min-f2", "min-f3")
#: the solutions ``bench plot`` decodes by default
DEFAULT_PICKS = ("knee", "min-f2", "min-f3")


def check_pick(pick: str) -> None:
    """``ValueError`` unless ``pick`` is one of :data:`PICKS` or a row number (``"0"``..) of a
    run's front."""
    if pick not in PICKS and not (isinstance(pick, str) and pick.isdigit()):
        raise ValueError(f"pick={pick!r}; use one of {', '.join(PICKS)} or a row number N >= 0")
