"""Paper 2's protocol numbers (section V): the defaults of learning and synthesis. Loading this module loads
nothing else, so the command line's help can quote them."""

PAPER_SYNERGIES = 3
"""Synergies kept: paper 2 keeps three for the Barrett hand."""
DEFAULT_COMPONENT_RANGE = (1, 30)
"""The numbers of Gaussians the BIC sweep tries, inclusive (paper 2's Fig. 3 goes up to about 30)."""
PAPER_TRIALS = 100
"""Synthesis trials."""
PAPER_START_RADIUS = 0.4
"""[m] radius of the ball around the object centre the synthesis starts are drawn in."""

TRAINING_ROWS = ("feasible", "held", "all")
"""Which rows of a grasp set a model learns from (the first is the default): those our exact checks call feasible,
those that held in the set's last physics test (its ``success`` column: ``validate``, any protocol), or every row
(a dataset whose grasps are all good by its maker's word, e.g. BODex output)."""
