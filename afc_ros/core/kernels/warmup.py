"""One call of every kernel with the argument types the loop uses (kernels.ready runs it)."""

from __future__ import annotations

import numpy as np

from . import afc, arm, baselines


def run_all() -> None:
    m, n_rules = 2, 81
    inp = np.zeros(5 * m)
    cfg = np.zeros(afc.N_SCALARS + 4 * m + m * m)
    cfg[afc.C_EPS0] = cfg[afc.C_DT] = 1e-3
    centers, inv_widths = np.tile([-1.25, 0.0, 1.25], 2 * m), np.full(3 * 2 * m, 2.0)
    sizes = np.full(2 * m, 3, dtype=np.int64)
    theta = np.zeros((m + m * m, n_rules))
    afc.afc_update(inp, cfg, centers, inv_widths, sizes, theta, np.full(1, 0.01), np.empty(n_rules),
                   np.zeros(afc.out_size(m)))
    out, k2, lim = np.zeros(5), np.eye(2), np.zeros(2)
    baselines.pd_update(np.zeros(10), k2, k2, lim, lim, out)
    baselines.ct_update(np.zeros(10), np.ones(4), lim, lim, lim, out)
    pcfg = np.zeros(arm.P_SIZE)
    pcfg[arm.P_A:arm.P_A + 2] = pcfg[arm.P_A_LOADED:arm.P_A_LOADED + 2] = 1.0
    pcfg[arm.P_DT], pcfg[arm.P_SUBSTEPS] = 1e-3, 1.0
    arm.plant_period(0.0, np.zeros(4), 0.0, 0.0, pcfg, np.zeros((2, 2)), np.zeros(4))
