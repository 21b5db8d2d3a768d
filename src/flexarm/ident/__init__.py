"""Subspace identification of MIMO linear models from input/output records.

Seed 000, section 5: the arm's joint-angle -> tip-position model was identified by CVA
subspace identification (10 states, 3 inputs, 3 outputs, D = 0).

>>> from flexarm.ident import load_csv, identify
>>> from flexarm.ident.validation import compare
>>> data = load_csv("log.csv", inputs=["u1", "u2", "u3"], outputs=["y1", "y2", "y3"]).detrend()
>>> est, val = data.split(0.3)                  # the last 30 % held out
>>> model = identify(est)                       # MOESP, order scanned, stable, simulation focus
>>> compare(model, val).vaf_percent             # held-out simulation VAF [%]
>>> identify(est, order=10, method="cva", include_d=False)   # the seed's settings

Modules: ``estimate`` (the entry point and its defaults), ``lq`` / ``gram`` (data
reductions), ``subspace`` (N4SID, MOESP, CVA), ``pbsid`` (closed loop), ``orders``
(order scan), ``stability``, ``refit`` (simulation-focused B, D), ``arx``, ``pem``
(refinement, pole uncertainty), ``residuals``, ``spectral`` (Welch, Bode), ``validation``,
``loaders`` / ``data`` (records), ``excitation``, ``model`` (the model, export, d2c).
"""

from flexarm.ident.arx import arx
from flexarm.ident.data import IOData, load_csv, load_npz, make_iodata, save_npz
from flexarm.ident.estimate import METHODS, IdentWarning, identify
from flexarm.ident.lq import hankel_lq
from flexarm.ident.model import (
    IdentifiedModel,
    d2c,
    d2c_tustin,
    export_mat,
    load_identified_model,
    save_model,
)
from flexarm.ident.refit import refit_input_matrix
from flexarm.ident.stability import spectral_radius, stabilise
from flexarm.ident.subspace import kalman_gain, select_order

__all__ = [
    "IOData",
    "IdentWarning",
    "IdentifiedModel",
    "METHODS",
    "arx",
    "d2c",
    "d2c_tustin",
    "export_mat",
    "hankel_lq",
    "identify",
    "kalman_gain",
    "load_csv",
    "load_identified_model",
    "load_npz",
    "make_iodata",
    "refit_input_matrix",
    "save_model",
    "save_npz",
    "select_order",
    "spectral_radius",
    "stabilise",
]
