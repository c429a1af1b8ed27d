"""depp-marl baselines: SB3-compatible cooperative MARL algorithms (IQL, VDN, QMIX, Qatten, QPLEX, OW-/CW-QMIX, RIIT, VMIX, LICA, DOP).

    from baselines import QMIX
    model = QMIX.from_preset("qmix", env="depp/Battle-3m-v0", seed=0)
    model.learn(200_000)

The ``depp`` command line (``baselines.cli``) trains, evaluates and reproduces the paper's matrix games.
"""

from baselines.algos import ALGOS, CWQMIX, DOP, IQL, LICA, OWQMIX, QMIX, QPLEX, RIIT, VDN, VMIX, WQMIX, Qatten, make_algo

__all__ = ["ALGOS", "CWQMIX", "DOP", "IQL", "LICA", "OWQMIX", "QMIX", "QPLEX", "RIIT", "VDN", "VMIX", "WQMIX", "Qatten", "make_algo"]
