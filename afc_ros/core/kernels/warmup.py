"""One call of every kernel with the argument types the loop uses (kernels.ready runs it).

The arguments are built by afc_ros.core.compiled, the kernels' only caller, from small real
design objects, so their layout has one home.
"""

from __future__ import annotations

import numpy as np

from . import afc, arm, baselines


def run_all() -> None:
    from ..arm import ArmParams
    from ..compiled import afc_design, plant_config
    from ..controller import AfcParams
    from ..fuzzy import FuzzyBasis
    from ..plant import Plant

    m = 2
    basis = FuzzyBasis.uniform(2 * m, [-1.25, 0.0, 1.25], 0.5)
    design = afc_design(AfcParams(), basis, 1e-3, np.zeros(m), internals=True)
    work = np.zeros(1 + afc.out_size(m) + basis.n_rules)
    work[0] = 0.01
    afc.afc_update(np.zeros(5 * m), design, np.zeros((m + m * m, basis.n_rules)), work)
    out, k2, lim = np.zeros(5), np.eye(2), np.zeros(2)
    baselines.pd_update(np.zeros(10), k2, k2, lim, lim, out)
    baselines.ct_update(np.zeros(10), np.ones(4), lim, lim, lim, out)
    arm.plant_period(0.0, np.zeros(4), 0.0, 0.0, plant_config(Plant(ArmParams(), 1e-3, 1)), np.zeros((2, 2)),
                     np.zeros(4))
