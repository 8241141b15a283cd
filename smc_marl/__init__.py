"""smc-marl: SMC-learning (Lazaric, Restelli, Bonarini, NIPS 2007) and its baselines.

Particle-policy actor-critic agents for continuous-action PettingZoo games.
"""

from .agents import ContinuousQLearning, DiscreteSarsa, SMCLearner, TileCodingSarsa
from .training import History, evaluate, train, train_gym

__version__ = "0.1.0"

__all__ = [
    "SMCLearner",
    "DiscreteSarsa",
    "TileCodingSarsa",
    "ContinuousQLearning",
    "train", "evaluate", "train_gym", "History", "__version__"]
from .agents import AdaptiveSMCLearner  # noqa: E402

__all__ += ["AdaptiveSMCLearner"]
from .agents import SoftParticleLearner  # noqa: E402

__all__ += ["SoftParticleLearner"]
