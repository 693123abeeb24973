"""One call of every kernel with the argument types the loop uses (kernels.ready runs it)."""

from __future__ import annotations

import numpy as np

from . import afc, arm, baselines


def run_all() -> None:
    m, n_rules = 2, 81
    design = np.zeros(afc.N_SCALARS + 4 * m + m * m + 2 * m + 2 * 3 * 2 * m)  # 3 sets per input
    design[afc.C_EPS0] = design[afc.C_DT] = 1e-3
    start = afc.N_SCALARS + 4 * m + m * m
    design[start:start + 2 * m] = 3.0
    design[start + 2 * m:start + 8 * m] = np.tile([-1.25, 0.0, 1.25], 2 * m)
    design[start + 8 * m:] = 2.0
    work = np.zeros(1 + afc.out_size(m) + n_rules)
    work[0] = 0.01
    afc.afc_update(np.zeros(5 * m), design, np.zeros((m + m * m, n_rules)), work)
    out, k2, lim = np.zeros(5), np.eye(2), np.zeros(2)
    baselines.pd_update(np.zeros(10), k2, k2, lim, lim, out)
    baselines.ct_update(np.zeros(10), np.ones(4), lim, lim, lim, out)
    pcfg = np.zeros(arm.P_SIZE)
    pcfg[arm.P_A:arm.P_A + 2] = pcfg[arm.P_A_LOADED:arm.P_A_LOADED + 2] = 1.0
    pcfg[arm.P_DT], pcfg[arm.P_SUBSTEPS] = 1e-3, 1.0
    arm.plant_period(0.0, np.zeros(4), 0.0, 0.0, pcfg, np.zeros((2, 2)), np.zeros(4))
