"""morl: multi-objective reinforcement learning.

The root package stays light on purpose: ``import morl.scalarizers`` first imports this file,
and other projects rely on the scalarizers importing neither torch, gymnasium nor pymunk.
"""

__version__ = "0.1.0"
