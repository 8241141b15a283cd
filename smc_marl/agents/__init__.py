"""The agents: SMC-learning and the paper's three baselines."""

from .continuous_q import ContinuousQLearning
from .discrete_sarsa import DiscreteSarsa
from .smc import SMCLearner
from .tile_coding import TileCodingSarsa

__all__ = ["SMCLearner", "DiscreteSarsa", "TileCodingSarsa", "ContinuousQLearning"]
from .adaptive_smc import AdaptiveSMCLearner  # noqa: E402

__all__ += ["AdaptiveSMCLearner"]
from .soft_particles import SoftParticleLearner  # noqa: E402

__all__ += ["SoftParticleLearner"]
